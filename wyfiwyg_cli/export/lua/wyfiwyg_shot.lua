-- wyfiwyg: flies a planned shot on board, on the plan's own clock (written by `wyfiwyg fly`).
--
-- When ArduCopter's AUTO reaches the mission's NAV_SCRIPT_TIME item, AUTO's guided position controller
-- takes its targets from this script. The script reads the shot's setpoints, ten a second, from
-- wyfiwyg_shot.txt beside it and hands each to the controller when its time comes (moved on by its own
-- velocity and acceleration for the time since, so that no setpoint is late), the camera's angles to the
-- mount, and ends the item after the last one. It needs no link: the vehicle flies the shot alone.
-- The file: a header "wyfiwyg-setpoints 2 <tag> <rows> <duration s> <peak speed m/s>", then the rows.
-- A setpoint row: t (s) latitude longitude (1e-7 deg) altitude (cm above sea level) v_n v_e v_d (m/s)
-- a_n a_e a_d (m/s^2) yaw (deg) yaw rate (deg/s) camera pitch (deg, earth frame, + up) pan (deg, body
-- frame). Each position is placed in the vehicle's own frame (from its EKF origin) as it is read.
-- The tag is the 32-bit FNV-1a of every byte after the tag and its space (the rest of the header, its
-- newline and all the rows), the mission item carries it, and the script recomputes it before it flies
-- anything: at boot (it says "ready" only for a file that checks out) and again as the item starts
-- (the vehicle holds where it is meanwhile). The rows must be as many as the header says, on a clock
-- that only runs forward, end at its duration, and no row may lie further from the one before than
-- the shot's peak speed covers in the time between them (with a margin). Otherwise nothing is flown,
-- the item ends and the vehicle says why. The hash needs only integer arithmetic that wraps or masks
-- alike in 32 and 64 bits (ArduPilot's Lua has 32-bit integers).

local NAME = "wyfiwyg_shot.txt"
local DIRS = { "/APM/scripts/", "scripts/", "./scripts/" }
local PERIOD_MS = 10
local INFO, WARNING = 6, 4
local COLUMNS = 14
local ROW_PATTERN = "^" .. string.rep("(%S+) ", COLUMNS - 1) .. "(%S+)$" -- the values, one space apart
local START_RADIUS_M = 5.0 -- how far from the shot's first setpoint the vehicle may be when the item starts
local ROWS_PER_CHECK = 8 -- rows checked per update: some 5000 VM instructions, half SCR_VM_I_COUNT's 10000
local LEAP_FACTOR, LEAP_SLACK_M = 1.25, 0.1 -- a row may lie this far beyond what the peak speed covers
local FNV_BASIS = 0x811C9DC5 -- FNV-1a, 32 bits (its prime, 16777619, is written out in fnv_line)
local METRES_PER_E7 = 0.011131884502145034 -- ArduPilot's LOCATION_SCALING_FACTOR

local header = nil -- { tag, rows, duration, speed, rest }
local file = nil
local check = nil -- the check in progress (a reader): at boot, or as the item starts
local reader = nil -- the rows being flown, checked as they are read
local now_row, next_row = nil, nil
local running_id = nil -- the NAV_SCRIPT_TIME item being flown
local last_id = nil -- the last one started (an item stays current for a moment after it is done)
local start_ms = 0

local function open_data()
  for _, dir in ipairs(DIRS) do
    local f = io.open(dir .. NAME, "r")
    if f then
      return f
    end
  end
  return nil
end

-- North, east, up (cm) of a location from the EKF origin, or nil (no origin yet).
local function from_origin(loc)
  local ok, v = pcall(function() return loc:get_vector_from_origin_NEU_cm() end)
  if not ok then -- firmware before 4.7 names it without the unit
    v = loc:get_vector_from_origin_NEU()
  end
  return v
end

-- FNV-1a of the bytes of `s` and a newline, on from `h`, eight bytes a step (the constants inline: each
-- byte then costs three VM instructions). The mask keeps 32 bits where integers are 64; where they are
-- 32 the product wraps to the same bits and the mask (-1) changes nothing.
local function fnv_line(h, s)
  local byte, n, i = string.byte, #s, 1
  while i + 7 <= n do
    local a, b, c, d, e, f, g, k = byte(s, i, i + 7)
    h = ((h ~ a) * 16777619) & 0xFFFFFFFF
    h = ((h ~ b) * 16777619) & 0xFFFFFFFF
    h = ((h ~ c) * 16777619) & 0xFFFFFFFF
    h = ((h ~ d) * 16777619) & 0xFFFFFFFF
    h = ((h ~ e) * 16777619) & 0xFFFFFFFF
    h = ((h ~ f) * 16777619) & 0xFFFFFFFF
    h = ((h ~ g) * 16777619) & 0xFFFFFFFF
    h = ((h ~ k) * 16777619) & 0xFFFFFFFF
    i = i + 8
  end
  for j = i, n do
    h = ((h ~ byte(s, j)) * 16777619) & 0xFFFFFFFF
  end
  return ((h ~ 10) * 16777619) & 0xFFFFFFFF
end

-- The header: "wyfiwyg-setpoints 2 <tag> <rows> <duration s> <peak speed m/s>"
local function read_header(f)
  local line = f:read("l")
  if line == nil then
    return nil
  end
  local tag, rest = string.match(line, "^wyfiwyg%-setpoints 2 (%x%x%x%x%x%x%x%x) (.*)$")
  if tag == nil then
    return nil
  end
  local rows, duration, speed = string.match(rest, "^(%d+) ([%d%.]+) ([%d%.]+)$")
  if rows == nil then
    return nil
  end
  return { tag = tag, rows = tonumber(rows), duration = tonumber(duration), speed = tonumber(speed), rest = rest }
end

-- A reader of the rows after `hdr`: each row as read (positions as in the file), hashed and checked
-- against the one before.
local function new_reader(f, hdr)
  return { file = f, header = hdr, hash = fnv_line(FNV_BASIS, hdr.rest), count = 0, prev = nil }
end

-- The next row, or nil and nil at the end of the file, or nil and what is wrong with it.
local function read_row(r)
  local line = r.file:read("l")
  if line == nil then
    return nil, nil
  end
  r.hash = fnv_line(r.hash, line)
  r.count = r.count + 1
  local row = { string.match(line, ROW_PATTERN) }
  for i = 1, COLUMNS do
    row[i] = tonumber(row[i])
    if row[i] == nil then
      return nil, string.format("row %d is damaged", r.count)
    end
  end
  local prev = r.prev
  if prev then
    local dt = row[1] - prev[1]
    if dt <= 0 then
      return nil, string.format("row %d goes back in time (%.2f s after %.2f s)", r.count, row[1], prev[1])
    end
    local north = (row[2] - prev[2]) * METRES_PER_E7
    local east = (row[3] - prev[3]) * METRES_PER_E7 * math.cos(math.rad(row[2] * 1e-7))
    local up = (row[4] - prev[4]) * 0.01
    local leap = math.sqrt(north * north + east * east + up * up)
    local reach = LEAP_FACTOR * r.header.speed * dt + LEAP_SLACK_M
    if leap > reach then
      return nil, string.format("row %d leaps %.0f m in %.2f s (%.1f m at most)", r.count, leap, dt, reach)
    end
  end
  r.prev = row
  return row, nil
end

-- Whether the rows read to the end of the file are the ones `hdr` names: nil, or what is wrong.
local function whole(r)
  local hdr = r.header
  if r.count ~= hdr.rows then
    return string.format("holds %d of its %d setpoints", r.count, hdr.rows)
  end
  if r.prev == nil or math.abs(r.prev[1] - hdr.duration) > 0.0015 then
    return string.format("ends at %.2f s, not %.2f s", r.prev and r.prev[1] or 0.0, hdr.duration)
  end
  if (r.hash >> 16) & 0xFFFF ~= tonumber(hdr.tag:sub(1, 4), 16) or r.hash & 0xFFFF ~= tonumber(hdr.tag:sub(5, 8), 16) then
    return "fails its checksum: it is not shot " .. hdr.tag
  end
  return nil
end

-- Hash and check up to ROWS_PER_CHECK more rows of `check`: "ok" once the whole file checks out,
-- what is wrong with it, or nil (more to read).
local function check_step()
  for _ = 1, ROWS_PER_CHECK do
    local row, problem = read_row(check)
    if problem then
      return problem
    end
    if row == nil then
      return whole(check) or "ok"
    end
  end
  return nil
end

-- The row as flown: its position placed in the vehicle's frame (north, east, down m), or nil (no EKF origin).
local function placed(row)
  local loc = Location()
  loc:lat(math.floor(row[2]))
  loc:lng(math.floor(row[3]))
  loc:alt(math.floor(row[4]))
  local neu = from_origin(loc)
  if neu == nil then
    return nil
  end
  local out = {}
  for i = 1, COLUMNS do
    out[i] = row[i]
  end
  out[2], out[3], out[4] = neu:x() * 0.01, neu:y() * 0.01, -neu:z() * 0.01
  return out
end

-- The next row to fly, or nil: at the end, or for a row that fails its check (which ends the item).
local function next_flown()
  local row, problem = read_row(reader)
  if problem then
    gcs:send_text(WARNING, "wyfiwyg: " .. NAME .. " " .. problem .. ": stopped")
    return nil
  end
  return row and placed(row)
end

local function vector(x, y, z)
  local v = Vector3f()
  v:x(x)
  v:y(y)
  v:z(z)
  return v
end

local function wrap180(deg)
  return (deg + 180.0) % 360.0 - 180.0
end

-- The setpoint of `row`, `dt` seconds after its time.
local function send(row, dt)
  local h = 0.5 * dt * dt
  local pos = vector(row[2] + row[5] * dt + row[8] * h, row[3] + row[6] * dt + row[9] * h,
    row[4] + row[7] * dt + row[10] * h)
  local vel = vector(row[5] + row[8] * dt, row[6] + row[9] * dt, row[7] + row[10] * dt)
  local acc = vector(row[8], row[9], row[10])
  local yaw = wrap180(row[11] + row[12] * dt)
  if not vehicle:set_target_posvelaccel_NED(pos, vel, acc, true, yaw, true, row[12], false) then
    gcs:send_text(WARNING, "wyfiwyg: the vehicle refused a setpoint")
  end
  -- The camera's heading in the earth frame: the mount pans by what the body's yaw trails.
  mount:set_angle_target(0, 0, row[13], wrap180(yaw + row[14]), true)
end

local function finish(text, severity)
  if file then
    file:close()
    file = nil
  end
  if running_id then
    vehicle:nav_script_time_done(running_id)
  end
  running_id, check, reader, now_row, next_row = nil, nil, nil, nil, nil
  gcs:send_text(severity or INFO, text)
end

local function refuse(problem)
  finish("wyfiwyg: " .. NAME .. " " .. problem .. ": not flying it", WARNING)
end

-- The tag's two halves as the signed 16-bit integers the mission item carries (its arg3, arg4).
local function tag_word(hex)
  local v = tonumber(hex, 16)
  return v >= 32768 and v - 65536 or v
end

-- The item has started: check the file it names before anything is flown (AUTO holds meanwhile).
local function start(id, arg3, arg4)
  if file then
    file:close()
  end
  last_id, running_id = id, id
  check, reader, now_row, next_row = nil, nil, nil, nil
  file = open_data()
  header = file and read_header(file)
  if not header then
    finish("wyfiwyg: no setpoints to fly (" .. NAME .. ")", WARNING)
    return
  end
  if tag_word(header.tag:sub(1, 4)) ~= arg3 or tag_word(header.tag:sub(5, 8)) ~= arg4 then
    finish("wyfiwyg: the mission is not for shot " .. header.tag .. ", which " .. NAME .. " holds: not flying it",
      WARNING)
    return
  end
  check = new_reader(file, header)
end

-- The next row to fly (placed in the vehicle's frame), or nil and what ended the rows early, if anything.
local function next_flown()
  local row, problem = read_row(reader)
  if row == nil then
    return nil, problem or whole(reader)
  end
  return placed(row), nil
end

-- The file has checked out: read it again from the top, and fly it from where the vehicle is.
local function fly()
  file:close()
  file = open_data()
  local again = file and read_header(file)
  if not again or again.tag ~= header.tag or again.rest ~= header.rest then
    refuse("changed as it was checked")
    return
  end
  reader = new_reader(file, header)
  local problem
  now_row, problem = next_flown()
  if now_row then
    next_row, problem = next_flown()
  end
  if problem then
    refuse(problem)
    return
  end
  -- The shot starts where the mission stopped the vehicle; anywhere else (the mission resumed after
  -- a pilot took over, say) its first setpoint would be a leap.
  local here = ahrs:get_relative_position_NED_origin()
  if now_row and here then
    local off = math.sqrt((here:x() - now_row[2]) ^ 2 + (here:y() - now_row[3]) ^ 2 + (here:z() - now_row[4]) ^ 2)
    if off > START_RADIUS_M then
      finish(string.format("wyfiwyg: the vehicle is %.1f m from the shot's start: not flying it", off), WARNING)
      return
    end
  end
  start_ms = millis():tofloat()
  gcs:send_text(INFO, "wyfiwyg: shot " .. header.tag .. " started")
end

-- At boot, with no item current: check the file, and say it is ready only once it checks out.
local function boot_step()
  local verdict = check_step()
  if verdict == "ok" then
    gcs:send_text(INFO, string.format("wyfiwyg: shot %s ready, %d setpoints, %.1f s", header.tag, header.rows,
      header.duration))
  elseif verdict then
    gcs:send_text(WARNING, "wyfiwyg: no shot to fly: " .. NAME .. " " .. verdict)
  end
  if verdict then
    file:close()
    file, check = nil, nil
  end
end

local function update()
  local id, _, _, _, arg3, arg4 = vehicle:nav_script_time()
  if not id then
    running_id = nil
    if check and not last_id then
      boot_step()
      return update, PERIOD_MS
    end
    return update, 100
  end
  if id ~= last_id then
    start(id, arg3, arg4)
  end
  if check then
    local verdict = check_step()
    if verdict == "ok" then
      check = nil
      fly()
    elseif verdict then
      refuse(verdict)
    end
    if check then
      return update, PERIOD_MS
    end
  end
  if not now_row then
    if running_id then
      finish("wyfiwyg: the setpoints ended early", WARNING)
    end
    return update, 100
  end
  local t = (millis():tofloat() - start_ms) * 0.001
  local problem
  while next_row and next_row[1] <= t do
    now_row = next_row
    next_row, problem = next_flown()
  end
  if problem then
    finish("wyfiwyg: " .. NAME .. " " .. problem .. ": stopped", WARNING)
    return update, 100
  end
  send(now_row, math.max(0.0, t - now_row[1]))
  if not next_row and t >= now_row[1] then
    finish("wyfiwyg: shot " .. header.tag .. " flown")
  end
  return update, PERIOD_MS
end

file = open_data()
header = file and read_header(file)
if header then
  check = new_reader(file, header)
else
  if file then
    file:close()
    file = nil
  end
  gcs:send_text(WARNING, "wyfiwyg: no shot to fly (" .. NAME .. " missing or damaged)")
end

return update, 100
