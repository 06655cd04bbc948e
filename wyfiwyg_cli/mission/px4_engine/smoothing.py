"""A port of PX4's lib/motion_planning VelocitySmoothing and PositionSmoothing (the jerk-limited
setpoints FlightTaskAuto flies a mission with), in float64 with PX4's order of operations.

One axis (VelocitySmoothing) reaches a velocity target with the least time: jerk up (T1), constant
acceleration (T2), jerk down (T3), the durations recomputed every step from the state reached. The
three axes are synchronised to the slowest. PositionSmoothing turns the waypoint triplet (previous,
current, next) into the velocity target: towards the current waypoint, or, turning, an L1 point
on the leg; at most the speed from which the vehicle can still slow to the corner speed at the
waypoint (computeXYSpeedFromWaypoints), never more than the leg's cruise speed.
"""

from __future__ import annotations

import math

EPS = 1.1920929e-07  # FLT_EPSILON


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


class VelocitySmoothing:
    """One axis: state (j, a, v, x), limits, the target velocity's T1..T3."""

    __slots__ = ("a", "v", "x", "a0", "v0", "x0", "max_jerk", "max_accel", "max_vel", "vel_sp",
                 "t_local", "direction", "T1", "T2", "T3")

    def __init__(self, a: float = 0.0, v: float = 0.0, x: float = 0.0):
        self.max_jerk = self.max_accel = self.max_vel = 0.0
        self.T1 = self.T2 = self.T3 = 0.0
        self.vel_sp = self.t_local = 0.0
        self.direction = 0
        self.reset(a, v, x)

    def reset(self, a: float, v: float, x: float) -> None:
        self.a, self.v, self.x = a, v, x
        self.a0, self.v0, self.x0 = a, v, x

    @property
    def total_time(self) -> float:
        return self.T1 + self.T2 + self.T3

    def _sat_t1(self, a0, j, T1):
        accel_T1 = a0 + j * T1
        if accel_T1 > self.max_accel:
            return (self.max_accel - a0) / j
        if accel_T1 < -self.max_accel:
            return (-self.max_accel - a0) / j
        return T1

    def _t1(self, a0, v3, j):
        delta = 2.0 * a0 * a0 + 4.0 * j * v3
        if delta < 0.0:
            return 0.0
        s = math.sqrt(delta)
        t_plus, t_minus = (-a0 + 0.5 * s) / j, (-a0 - 0.5 * s) / j
        T1 = 0.0
        if t_plus >= 0.0 and a0 / j + t_plus >= 0.0:
            T1 = t_plus
        elif t_minus >= 0.0 and a0 / j + t_minus >= 0.0:
            T1 = t_minus
        return max(self._sat_t1(a0, j, T1), 0.0)

    def _t1_given(self, T123, a0, v3, j):
        a, b = -j, j * T123 - a0
        delta = T123 * T123 * j * j + 2.0 * T123 * a0 * j - a0 * a0 - 4.0 * j * v3
        if delta < 0.0:
            return 0.0
        s = math.sqrt(delta)
        inv = 1.0 / (2.0 * a)
        t_plus, t_minus = max((-b + s) * inv, 0.0), max((-b - s) * inv, 0.0)
        T1 = 0.0
        if t_plus + (a0 / j + t_plus) <= T123 and a0 / j + t_plus >= 0.0:
            T1 = t_plus
        elif t_minus + (a0 / j + t_minus) <= T123 and a0 / j + t_minus >= 0.0:
            T1 = t_minus
        return self._sat_t1(a0, j, T1)

    def _vel_at_zero_acc(self):
        if abs(self.a) > EPS:
            j = -_sign(self.a) * self.max_jerk
            t = -self.a / j
            return self.v + self.a * t + 0.5 * j * t * t
        return self.v

    def update_durations(self, vel_setpoint: float) -> None:
        self.vel_sp = min(max(vel_setpoint, -self.max_vel), self.max_vel)
        self.t_local = 0.0
        self.a0, self.v0, self.x0 = self.a, self.v, self.x
        d = _sign(self.vel_sp - self._vel_at_zero_acc())
        self.direction = d if d != 0 else _sign(self.a)
        self._durations(None)

    def _durations(self, T123):
        j = self.direction * self.max_jerk
        dv = self.vel_sp - self.v
        if abs(j) <= EPS:
            self.T1 = self.T2 = self.T3 = 0.0
            return
        self.T1 = self._t1(self.a, dv, j) if T123 is None else self._t1_given(T123, self.a, dv, j)
        self.T3 = max(self.a / j + self.T1, 0.0)
        if T123 is None:
            den = self.a + j * self.T1
            T2 = 0.0
            if abs(den) > EPS:
                T1, T3, a0 = self.T1, self.T3, self.a
                T2 = (-0.5 * T1 * T1 * j - T1 * T3 * j - T1 * a0 + 0.5 * T3 * T3 * j - T3 * a0 + dv) / den
            self.T2 = max(T2, 0.0)
        else:
            self.T2 = max(T123 - self.T1 - self.T3, 0.0)

    def durations_given_total(self, T123: float) -> None:
        self._durations(T123)

    def update_traj(self, dt: float, stretch: float = 1.0) -> None:
        self.t_local += dt * stretch
        rem = self.t_local
        d, jm = self.direction, self.max_jerk
        t = min(rem, self.T1)
        j = d * jm
        a, v, x = self.a0, self.v0, self.x0
        x = x + v * t + 0.5 * a * t * t + j * t * t * t / 6.0
        v = v + a * t + 0.5 * j * t * t
        a = a + j * t
        rem -= t
        if rem > 0.0:
            t = min(rem, self.T2)
            x, v = x + v * t + 0.5 * a * t * t, v + a * t
            rem -= t
        if rem > 0.0:
            t = min(rem, self.T3)
            j = -d * jm
            x = x + v * t + 0.5 * a * t * t + j * t * t * t / 6.0
            v = v + a * t + 0.5 * j * t * t
            a = a + j * t
            rem -= t
        if rem > 0.0:
            a = 0.0
            x = x + v * rem
        self.a, self.v, self.x = a, v, x


def synchronise(axes: list[VelocitySmoothing]) -> None:
    """VelocitySmoothing::timeSynchronization: every axis ends when the slowest does."""
    longest = max(range(len(axes)), key=lambda i: axes[i].total_time)
    desired = axes[longest].total_time
    if desired > EPS:
        for i, ax in enumerate(axes):
            if i != longest and ax.total_time < desired:
                ax.durations_given_total(desired)


def max_speed_from_distance(jerk: float, accel: float, distance: float, final_speed: float) -> float:
    """TrajMath computeMaxSpeedFromDistance: the speed from which `distance` suffices to slow to
    `final_speed` with a conservative acceleration ramp."""
    b = 4.0 * accel * accel / jerk
    c = -2.0 * accel * distance - final_speed * final_speed
    return max(0.5 * (-b + math.sqrt(b * b - 4.0 * c)), final_speed)


def max_speed_in_waypoint(alpha: float, accel: float, radius: float) -> float:
    """TrajMath computeMaxSpeedInWaypoint: the speed on the circle tangent to both legs at `radius`."""
    return math.sqrt(accel * radius * math.tan(alpha / 2.0))


def _unit(x: float, y: float, z: float = 0.0) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    return (x / n, y / n, z / n) if n > EPS else (0.0, 0.0, 0.0)


def _clamp(vel: list[float], xy_max: float, z_max: float, accuracy: float = 0.5) -> list[float]:
    """clampToXYNorm then clampToZNorm: the whole vector scaled to the limit, or, where both the limit
    and the component are below `accuracy`, only that component."""
    xy = math.hypot(vel[0], vel[1])
    scale = xy_max / xy if xy > EPS else 1.0
    if scale < 1.0:
        vel = [vel[0] * scale, vel[1] * scale, vel[2]] if xy_max < accuracy and xy < accuracy else \
            [c * scale for c in vel]
    z = abs(vel[2])
    scale = z_max / z if z > EPS else 1.0
    if scale < 1.0:
        vel = [vel[0], vel[1], vel[2] * scale] if z_max < accuracy and z < accuracy else [c * scale for c in vel]
    return vel


class PositionSmoothing:
    """Three VelocitySmoothing axes (NED m) driven towards the waypoint triplet, as FlightTaskAuto does."""

    def __init__(self, params, position):
        self.p = params
        self.axes = [VelocitySmoothing(0.0, 0.0, float(c)) for c in position]
        self.max_speed_previous = 0.0
        self.going_up = False  # the last velocity target climbed: MPC_ACC_UP_MAX and MPC_Z_V_AUTO_UP apply
        self.cruise = params.cruise
        self.acceptance = params.acceptance_radius
        for ax in self.axes[:2]:
            ax.max_jerk, ax.max_accel, ax.max_vel = params.jerk, params.acc_xy, params.vel_max_xy
        self.axes[2].max_jerk = params.jerk

    @property
    def position(self):
        return [ax.x for ax in self.axes]

    @property
    def velocity(self):
        return [ax.v for ax in self.axes]

    def _turning(self, target) -> bool:
        vx, vy = self.axes[0].v, self.axes[1].v
        px, py = self.axes[0].x, self.axes[1].x
        ux, uy, _ = _unit(vx, vy)
        tx, ty = target[0] - px, target[1] - py
        wx, wy, _ = _unit(tx, ty)
        return math.hypot(vx, vy) > 0.2 and ux * wx + uy * wy < 0.98 and math.hypot(tx, ty) > self.acceptance

    def _start_speed(self, start, target, nxt, exit_speed) -> float:
        """computeStartXYSpeedFromWaypoints."""
        p = self.p
        d_next = math.hypot(target[0] - nxt[0], target[1] - nxt[1])
        speed_at_target = 0.0
        if d_next > 0.001 and not d_next < self.acceptance:
            a = _unit(target[0] - start[0], target[1] - start[1])
            b = _unit(target[0] - nxt[0], target[1] - nxt[1])
            alpha = math.acos(max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1])))
            alpha = min(max(alpha, 0.0), math.pi - EPS)
            turn = max_speed_in_waypoint(alpha, p.traj_p * p.acc_xy, self.acceptance)
            speed_at_target = min(turn, exit_speed, self.cruise)
        dist = math.hypot(start[0] - target[0], start[1] - target[1])
        return min(self.cruise, max_speed_from_distance(p.jerk, p.acc_xy, dist, speed_at_target))

    def _max_xy_speed(self, waypoints) -> float:
        pts = [self.position, waypoints[1], waypoints[2]]
        speed = 0.0
        for i in (1, 0):
            speed = self._start_speed(pts[i], pts[i + 1], pts[min(i + 2, 2)], speed)
        return speed

    def _max_z_speed(self, waypoints) -> float:
        z_ax = self.axes[2]
        start, target, nxt = self.position, waypoints[1], waypoints[2]
        arrival = 0.0
        if abs(target[2] - nxt[2]) > 0.001:
            s = (math.hypot(start[0], start[1]), start[2])
            t = (math.hypot(target[0], target[1]), target[2])
            n = (math.hypot(nxt[0], nxt[1]), nxt[2])
            a, b = _unit(t[0] - s[0], t[1] - s[1]), _unit(t[0] - n[0], t[1] - n[1])
            alpha = min(max(math.acos(max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1]))), 0.0), math.pi - EPS)
            arrival = min(max_speed_in_waypoint(alpha, z_ax.max_accel, self.p.altitude_radius), z_ax.max_vel)
        dist = abs(target[2] - start[2])
        return min(z_ax.max_vel, max_speed_from_distance(z_ax.max_jerk, z_ax.max_accel, dist, arrival))

    def _l1_point(self, waypoints):
        pos = self.position
        prev, target = waypoints[0], waypoints[1]
        u = _unit(target[0] - prev[0], target[1] - prev[1], target[2] - prev[2])
        along = sum((pos[k] - prev[k]) * u[k] for k in range(3))
        closest = [prev[k] + u[k] * along for k in range(3)]
        cross = math.dist(closest, pos)
        l1 = max(self.acceptance, 5.0)
        ahead = math.sqrt(l1 * l1 - cross * cross) if l1 > cross else 0.0
        return [closest[k] + ahead * u[k] for k in range(3)]

    def step(self, waypoints, dt: float, vehicle=None, stop: bool = False) -> None:
        """One FlightTaskAuto update: the velocity target from the triplet, then the axes advanced
        (PositionSmoothing::_generateTrajectory integrates first, then sets the new durations)."""
        z = self.axes[2]
        target = waypoints[1]
        # FlightTaskAuto::_updateTrajConstraints: up or down by the previous target's sign (NED).
        z.max_vel, z.max_accel = (self.p.vel_up, self.p.acc_up) if self.going_up else (self.p.vel_down, self.p.acc_down)
        if stop:
            vel = [0.0, 0.0, 0.0]
        else:
            turning = self._turning(target)
            crossing = self._l1_point(waypoints) if turning else target
            pos = self.position
            u = _unit(*(crossing[k] - pos[k] for k in range(3)))
            xy_speed = self._max_xy_speed(waypoints)
            z_speed = self._max_z_speed(waypoints)
            if turning:
                xy_speed = min(self.max_speed_previous, xy_speed)
            else:
                self.max_speed_previous = xy_speed
            norm = math.sqrt(xy_speed * xy_speed + z_speed * z_speed)
            vel = _clamp([u[k] * norm for k in range(3)], xy_speed, z_speed)
        self.going_up = vel[2] < 0.0
        stretch = 1.0
        if vehicle is not None and self.p.err_max > EPS:
            ex, ey = self.axes[0].x - vehicle[0], self.axes[1].x - vehicle[1]
            if ex * self.axes[0].v + ey * self.axes[1].v >= 0.0:
                stretch = 1.0 - min(max(math.hypot(ex, ey) / self.p.err_max, 0.0), 1.0)
        for ax in self.axes:
            ax.update_traj(dt, stretch)
        for ax, v in zip(self.axes, vel, strict=True):
            ax.update_durations(v)
        synchronise(self.axes)


G = 9.80665


class Vehicle:
    """The airframe under mc_pos_control (NED): velocity = feed-forward + MPC_XY_P x position error,
    acceleration = feed-forward + PID of the velocity error (tilt-limited), less the airframe's linear
    drag, which the controller does not know of (its integrator takes it up, slowly)."""

    def __init__(self, params, position, velocity):
        self.p = params
        self.pos, self.vel = list(position), list(velocity)
        self.acc = [0.0, 0.0, 0.0]
        self.integral = [params.drag * v for v in velocity[:2]] + [0.0]  # trimmed for the speed it has

    def step(self, sp_pos, sp_vel, sp_acc, dt: float) -> None:
        p = self.p
        kp = (p.pos_p_xy, p.pos_p_xy, p.pos_p_z)
        kv = (p.vel_p_xy, p.vel_p_xy, p.vel_p_z)
        ki = (p.vel_i_xy, p.vel_i_xy, p.vel_i_z)
        kd = (p.vel_d_xy, p.vel_d_xy, 0.0)
        cmd = []
        for k in range(3):
            err = sp_vel[k] + kp[k] * (sp_pos[k] - self.pos[k]) - self.vel[k]
            cmd.append(sp_acc[k] + kv[k] * err + self.integral[k] - kd[k] * self.acc[k])
            self.integral[k] += ki[k] * err * dt
        limit = G * math.tan(p.tilt_max)
        xy = math.hypot(cmd[0], cmd[1])
        if xy > limit:
            cmd[0], cmd[1] = cmd[0] * limit / xy, cmd[1] * limit / xy
        for k in range(3):
            self.acc[k] = cmd[k] - p.drag * self.vel[k]
            self.vel[k] += self.acc[k] * dt
            self.pos[k] += self.vel[k] * dt
