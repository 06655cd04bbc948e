"""The shot format (docs/shot-format.md): YAML with file:line marks (`yamlmarks`), the types the rest
of the program sees (`types`), the checks with one message per problem (`checks`), loading and what
the format fills in (`load`), vehicle profiles (`vehicle`), the scene's keep-out geometry (`scene`),
convex polygons and fences (`polygons`, `fence`), the JSON Schema (`schema`), and re-timed files
written with the user's comments kept (`retime_yaml`)."""
