-- wyfiwyg: flies a planned shot on board, on the plan's own clock (written by `wyfiwyg fly`).
--
-- When ArduCopter's AUTO reaches the mission's NAV_SCRIPT_TIME item, AUTO's guided position controller
-- takes its targets from this script. The script reads the shot's setpoints, ten a second, from
-- wyfiwyg_shot.txt beside it and hands each to the controller when its time comes (moved on by its own
-- velocity and acceleration for the time since, so that no setpoint is late), the camera's angles to the
-- mount, and ends the item after the last one. It needs no link: the vehicle flies the shot alone.
-- A setpoint row: t (s) latitude longitude (1e-7 deg) altitude (cm above sea level) v_n v_e v_d (m/s)
-- a_n a_e a_d (m/s^2) yaw (deg) yaw rate (deg/s) camera pitch (deg, earth frame, + up) pan (deg, body
-- frame). Each position is placed in the vehicle's own frame (from its EKF origin) as it is read.

local NAME = "wyfiwyg_shot.txt"
local DIRS = { "/APM/scripts/", "scripts/", "./scripts/" }
local PERIOD_MS = 10
local INFO, WARNING = 6, 4
local COLUMNS = 14
local START_RADIUS_M = 5.0 -- how far from the shot's first setpoint the vehicle may be when the item starts

local header = nil -- { tag, rows, duration }
local file = nil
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

local function read_row(f)
  local row = {}
  for i = 1, COLUMNS do
    local v = f:read("n")
    if v == nil then
      return nil
    end
    row[i] = v
  end
  local loc = Location()
  loc:lat(math.floor(row[2]))
  loc:lng(math.floor(row[3]))
  loc:alt(math.floor(row[4]))
  local neu = from_origin(loc)
  if neu == nil then
    return nil
  end
  row[2], row[3], row[4] = neu:x() * 0.01, neu:y() * 0.01, -neu:z() * 0.01
  return row
end

-- The header: "wyfiwyg-setpoints 1 <tag> <rows> <duration s>"
local function read_header(f)
  local line = f:read("l")
  if line == nil then
    return nil
  end
  local tag, rows, duration = string.match(line, "^wyfiwyg%-setpoints 1 (%x+) (%d+) ([%d%.]+)")
  if tag == nil then
    return nil
  end
  return { tag = tag, rows = tonumber(rows), duration = tonumber(duration) }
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

local function finish(text)
  if file then
    file:close()
    file = nil
  end
  if running_id then
    vehicle:nav_script_time_done(running_id)
  end
  running_id = nil
  gcs:send_text(INFO, text)
end

-- The tag's two halves as the signed 16-bit integers the mission item carries (its arg3, arg4).
local function tag_word(hex)
  local v = tonumber(hex, 16)
  return v >= 32768 and v - 65536 or v
end

local function start(id, arg3, arg4)
  if file then
    file:close()
  end
  last_id = id
  file = open_data()
  header = file and read_header(file)
  if not header then
    running_id = id
    finish("wyfiwyg: no setpoints to fly (" .. NAME .. ")")
    return
  end
  if tag_word(header.tag:sub(1, 4)) ~= arg3 or tag_word(header.tag:sub(5, 8)) ~= arg4 then
    running_id = id
    now_row = nil
    finish("wyfiwyg: the mission is not for shot " .. header.tag .. ", which " .. NAME .. " holds: not flying it")
    return
  end
  running_id = id
  start_ms = millis():tofloat()
  now_row = read_row(file)
  next_row = read_row(file)
  -- The shot starts where the mission stopped the vehicle; anywhere else (the mission resumed after
  -- a pilot took over, say) its first setpoint would be a leap.
  local here = ahrs:get_relative_position_NED_origin()
  if now_row and here then
    local off = math.sqrt((here:x() - now_row[2]) ^ 2 + (here:y() - now_row[3]) ^ 2 + (here:z() - now_row[4]) ^ 2)
    if off > START_RADIUS_M then
      now_row = nil
      finish(string.format("wyfiwyg: the vehicle is %.1f m from the shot's start: not flying it", off))
      return
    end
  end
  gcs:send_text(INFO, "wyfiwyg: shot " .. header.tag .. " started")
end

local function update()
  local id, _, _, _, arg3, arg4 = vehicle:nav_script_time()
  if not id then
    running_id = nil
    return update, 100
  end
  if id ~= last_id then
    start(id, arg3, arg4)
  end
  if not now_row then
    if running_id then
      finish("wyfiwyg: the setpoints ended early")
    end
    return update, 100
  end
  local t = (millis():tofloat() - start_ms) * 0.001
  while next_row and next_row[1] <= t do
    now_row = next_row
    next_row = read_row(file)
  end
  send(now_row, math.max(0.0, t - now_row[1]))
  if not next_row and t >= now_row[1] then
    finish("wyfiwyg: shot " .. header.tag .. " flown")
    now_row = nil
  end
  return update, PERIOD_MS
end

local f = open_data()
if f then
  header = read_header(f)
  f:close()
end
if header then
  gcs:send_text(INFO, string.format("wyfiwyg: shot %s ready, %d setpoints, %.1f s", header.tag, header.rows,
    header.duration))
else
  gcs:send_text(WARNING, "wyfiwyg: no shot to fly (" .. NAME .. " missing or damaged)")
end

return update, 100
