"""`wyfiwyg watch`: shot files re-planned on every save and shown on a page that updates itself.

files.py watches the files, replan.py plans them off the request path (a newer save supersedes an
older re-plan), payload.py turns a plan into what the page draws, frames.py renders the camera's view,
server.py serves the page (static/) and those on 127.0.0.1 only.
"""
