"""AP_Math/SCurve.cpp: the jerk-limited straight-line path of one leg and the blending of two legs
at a corner."""

from __future__ import annotations

from bisect import bisect_right

from wyfiwyg_cli.mission.ardupilot_engine.f32 import (
    _F0,
    _MAX,
    _MIN,
    F32,
    M_PI,
    _cosf,
    _internal_error,
    _is_equal,
    _is_finite,
    _is_negative,
    _is_positive,
    _is_zero,
    _kinematic_limit,
    _powf,
    _safe_sqrt,
    _sinf,
    _v2_length,
    _v3,
    _v3_is_zero,
    _v3_length,
    _v3_length_squared,
)

SEG_INIT = 0
SEG_ACCEL_MAX = 4
SEG_ACCEL_END = 7
SEG_SPEED_CHANGE_END = 14
SEG_CONST = 15
SEG_DECEL_START = 15
SEG_DECEL_END = 22
SEGMENTS_MAX = 23

CONSTANT_JERK = 0
POSITIVE_JERK = 1
NEGATIVE_JERK = 2


def _calculate_path(Sm, Jm, V0, Am, Vm, L):
    """SCurve::calculate_path -> (Jm_out, tj_out, t2_out, t4_out, t6_out); float32, C operation order."""
    if not (_is_positive(Sm) and _is_positive(Jm) and _is_positive(Am) and _is_positive(Vm) and _is_positive(L)):
        _internal_error("SCurve::calculate_path invalid inputs")
        return _F0, _F0, _F0, _F0, _F0
    if V0 >= Vm:  # noqa: SIM300 - ArduPilot's names
        # no velocity change so all segments as zero length
        return _F0, _F0, _F0, _F0, _F0

    tj = Jm * M_PI / (2 * Sm)
    At = _MIN(_MIN(Am, (Vm - V0) / (2.0 * tj)), (L + 4.0 * V0 * tj) / (4.0 * (tj * tj)))
    if abs(At) < Jm * tj:
        if _is_zero(V0):
            # we do not have a solution for non-zero initial velocity
            tj = _MIN(
                _MIN(
                    _MIN(tj, _powf((L * M_PI) / (8.0 * Sm), 1.0 / 4.0)),
                    _powf((Vm * M_PI) / (4.0 * Sm), 1.0 / 3.0),
                ),
                _safe_sqrt((Am * M_PI) / (2.0 * Sm)),
            )
            Jm = 2.0 * Sm * tj / M_PI
            Am = Jm * tj
        else:
            # When doing speed change we use fixed tj and adjust Jm for small changes
            Am = At
            Jm = Am / tj
        if (Vm <= V0 + 2.0 * Am * tj) or (L <= 4.0 * V0 * tj + 4.0 * Am * (tj * tj)):  # noqa: SIM300
            # solution = 0 - t6 t4 t2 = 0 0 0
            t2, t4, t6 = _F0, _F0, _F0
        else:
            # solution = 2 - t6 t4 t2 = 0 1 0
            t2 = _F0
            t4 = _MAX(_t4_const_accel(Am, Jm, V0, Vm, L, tj), _F0)
            t6 = _F0
    elif (Vm < V0 + Am * tj + (Am * Am) / Jm) or (
        L < 1.0 / (Jm * Jm) * (Am * Am * Am + Am * Jm * (V0 * 2.0 + Am * tj * 2.0)) + V0 * tj * 2.0 + Am * (tj * tj)  # noqa: SIM300
    ):
        # solution = 5 - t6 t4 t2 = 1 0 1: the acceleration is cut to what the speed and length allow
        s = _safe_sqrt((V0 * -4.0 + Vm * 4.0 + Jm * (tj * tj)) / Jm)
        a_speed = _MAX(Jm * (tj + s) * (-1.0 / 2.0), Jm * (tj - s) * (-1.0 / 2.0))
        p = (Jm * Jm) * (tj * tj) * (1.0 / 9.0) - Jm * V0 * (2.0 / 3.0)
        q = (
            -(Jm * Jm) * L * (1.0 / 2.0)
            + (Jm * Jm * Jm) * (tj * tj * tj) * (8.0 / 2.7e1)
            - Jm * tj * ((Jm * Jm) * (tj * tj) + Jm * V0 * 2.0) * (1.0 / 3.0)
            + (Jm * Jm) * V0 * tj
        )
        x = (
            _safe_sqrt(_powf(q, 2.0) - _powf(p, 3.0))
            + (Jm * Jm) * L * (1.0 / 2.0)
            - (Jm * Jm * Jm) * (tj * tj * tj) * (8.0 / 2.7e1)
            + Jm * tj * ((Jm * Jm) * (tj * tj) + Jm * V0 * 2.0) * (1.0 / 3.0)
            - (Jm * Jm) * V0 * tj
        )
        cbrt_x = _powf(x, 1.0 / 3.0)
        a_length = Jm * tj * (-2.0 / 3.0) + p * 1.0 / cbrt_x + cbrt_x
        Am = _MIN(_MIN(Am, a_speed), a_length)
        t2 = Am / Jm - tj
        t4 = _F0
        t6 = t2
    else:
        # solution = 7 - t6 t4 t2 = 1 1 1
        t2 = Am / Jm - tj
        t4 = _MAX(_t4_const_accel(Am, Jm, V0, Vm, L, tj), _F0)
        t6 = t2

    # check outputs and reset back to zero if necessary (tj_out is kept, as in ArduPilot)
    for v in (Jm, tj, t2, t4, t6):
        if not _is_finite(v) or _is_negative(v):
            _internal_error("SCurve::calculate_path invalid outputs")
            return _F0, tj, _F0, _F0, _F0
    return Jm, tj, t2, t4, t6


def _t4_const_accel(Am, Jm, V0, Vm, L, tj):
    """The constant-acceleration time t4 of calculate_path's solutions 2 and 7 (before the MAX(t4, 0))."""
    root = _safe_sqrt(
        (Am * Am * Am * Am) * (1.0 / 4.0)
        + (Jm * Jm) * (V0 * V0)
        + (Am * Am) * (Jm * Jm) * (tj * tj) * (1.0 / 4.0)
        + Am * (Jm * Jm) * L * 2.0
        - (Am * Am) * Jm * V0
        + (Am * Am * Am) * Jm * tj * (1.0 / 2.0)
        - Am * (Jm * Jm) * V0 * tj
    )
    t4_plus = ((Am * Am) * (-3.0 / 2.0) + root - Jm * V0 - Am * Jm * tj * (3.0 / 2.0)) / (Am * Jm)
    t4_minus = ((Am * Am) * (-3.0 / 2.0) - root - Jm * V0 - Am * Jm * tj * (3.0 / 2.0)) / (Am * Jm)
    return _MIN(-(V0 - Vm + Am * tj + (Am * Am) / Jm) / Am, _MAX(t4_plus, t4_minus))


# SCurve::calc_javp_for_segment_const_jerk
def _javp_const_jerk(t, J0, A0, V0, P0):
    return (
        J0,
        A0 + J0 * t,
        V0 + A0 * t + 0.5 * J0 * (t * t),
        P0 + V0 * t + 0.5 * A0 * (t * t) + (1.0 / 6.0) * J0 * (t * t * t),
    )


# SCurve::calc_javp_for_segment_incr_jerk (raised cosine jerk 0 -> Jm over tj)
def _javp_incr_jerk(t, tj, Jm, A0, V0, P0):
    if not _is_positive(tj):
        return _F0, A0, V0, P0
    Alpha = Jm * 0.5
    Beta = M_PI / tj
    s, c = _sinf(Beta * t), _cosf(Beta * t)
    return (
        Alpha * (1.0 - c),
        A0 + Alpha * t - (Alpha / Beta) * s,
        V0 + A0 * t + (Alpha * 0.5) * (t * t) + (Alpha / (Beta * Beta)) * c - Alpha / (Beta * Beta),
        P0 + V0 * t + 0.5 * A0 * (t * t) + (-Alpha / (Beta * Beta)) * t + Alpha * (t * t * t) / 6.0
        + (Alpha / (Beta * Beta * Beta)) * s,
    )  # fmt: skip


# SCurve::calc_javp_for_segment_decr_jerk (raised cosine jerk Jm -> 0 over tj)
def _javp_decr_jerk(t, tj, Jm, A0, V0, P0):
    if not _is_positive(tj):
        return _F0, A0, V0, P0
    Alpha = Jm * 0.5
    Beta = M_PI / tj
    AT = Alpha * tj
    VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
    PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * (tj * tj * tj))
    tt = t + tj
    s, c = _sinf(Beta * tt), _cosf(Beta * tt)
    return (
        Alpha * (1.0 - c),
        (A0 - AT) + Alpha * tt - (Alpha / Beta) * s,
        (V0 - VT) + (A0 - AT) * t + 0.5 * Alpha * tt * tt + (Alpha / (Beta * Beta)) * c - Alpha / (Beta * Beta),
        (P0 - PT) + (V0 - VT) * t + 0.5 * (A0 - AT) * (t * t) + (-Alpha / (Beta * Beta)) * tt
        + (Alpha / 6.0) * tt * tt * tt + (Alpha / (Beta * Beta * Beta)) * s,
    )  # fmt: skip


class SCurve:
    """A port of ArduPilot's SCurve: one straight leg's 23-segment jerk-limited path (float32, any units)."""

    __slots__ = (
        "snap_max", "jerk_max", "accel_max", "accel_z_max", "vel_max", "time", "position_sq", "num_segs",
        "jerk_ref", "seg_type", "end_time", "end_accel", "end_vel", "end_pos", "track", "delta_unit",
    )  # fmt: skip

    def __init__(self) -> None:
        # accel_z_max is not touched by init() in ArduPilot; AC_WPNav's objects start zeroed
        self.accel_z_max = _F0
        self.jerk_ref = [_F0] * SEGMENTS_MAX
        self.seg_type = [CONSTANT_JERK] * SEGMENTS_MAX
        self.end_time = [_F0] * SEGMENTS_MAX
        self.end_accel = [_F0] * SEGMENTS_MAX
        self.end_vel = [_F0] * SEGMENTS_MAX
        self.end_pos = [_F0] * SEGMENTS_MAX
        self.init()

    def copy(self) -> SCurve:
        """C++ assignment (`_scurve_prev_leg = _scurve_this_leg`)."""
        c = SCurve.__new__(SCurve)
        for name in SCurve.__slots__:
            v = getattr(self, name)
            setattr(c, name, list(v) if isinstance(v, list) else v)
        return c

    # SCurve::init - initialise and clear the path
    def init(self) -> None:
        self.snap_max = _F0
        self.jerk_max = _F0
        self.accel_max = _F0
        self.vel_max = _F0
        self.time = _F0
        self.num_segs = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, _F0, _F0)
        self.track = (_F0, _F0, _F0)
        self.delta_unit = (_F0, _F0, _F0)
        self.position_sq = _F0

    # SCurve::calculate_track - a path from origin to destination for the given speed, accel and jerk limits
    def calculate_track(
        self, origin, destination, speed_xy, speed_up, speed_down, accel_xy, accel_z, snap_maximum, jerk_maximum
    ):
        self.init()
        origin, destination = _v3(origin), _v3(destination)
        track_temp = (destination[0] - origin[0], destination[1] - origin[1], destination[2] - origin[2])
        # leave track as zero length if origin and destination are equal
        if _v3_is_zero(track_temp) or _is_zero(_v3_length_squared(track_temp)):
            return
        self.snap_max = F32(snap_maximum)
        self.jerk_max = F32(jerk_maximum)
        self._set_kinematic_limits(track_temp, speed_xy, speed_up, speed_down, accel_xy, accel_z)
        # avoid divide-by zeros. Path will be left as a zero length path
        if not (
            _is_positive(self.snap_max)
            and _is_positive(self.jerk_max)
            and _is_positive(self.accel_max)
            and _is_positive(self.vel_max)
        ):
            _internal_error("SCurve::calculate_track created zero length path")
            return
        self.track = track_temp
        track_length = _v3_length(track_temp)
        if _is_zero(track_length):
            self.delta_unit = (_F0, _F0, _F0)
        else:
            self.delta_unit = (track_temp[0] / track_length, track_temp[1] / track_length, track_temp[2] / track_length)
            self._add_segments(track_length)
        if not self._valid():
            _internal_error("SCurve::calculate_track invalid path")
            self.init()

    # SCurve::set_speed_max - change the speed limits of a path, possibly while it is being flown
    def set_speed_max(self, speed_xy, speed_up, speed_down) -> None:
        if self.num_segs != SEGMENTS_MAX:
            return
        # segment accelerations can not be changed after segment creation
        track_speed_max = _kinematic_limit(self.delta_unit, F32(speed_xy), F32(speed_up), abs(F32(speed_down)))
        if _is_equal(self.vel_max, track_speed_max):
            return  # new speed is equal to current speed maximum so no need to change anything
        if _is_zero(track_speed_max):
            return  # new speed is zero which is not supported
        self.vel_max = track_speed_max
        if self.time >= self.end_time[SEG_CONST]:
            return

        # re-calculate the s-curve path based on update speeds
        T, A, V, P = self.end_time, self.end_accel, self.end_vel, self.end_pos
        Pend = P[SEG_DECEL_END]
        Vend = _MIN(self.vel_max, V[SEG_DECEL_END])

        if _is_zero(self.time):
            # path has not started so we can recompute the path
            Vstart = _MIN(self.vel_max, V[SEG_INIT])
            self.num_segs = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, _F0, _F0)
            self._add_segments(Pend)
            self.set_origin_speed_max(Vstart)
            self.set_destination_speed_max(Vend)
            return

        if T[SEG_ACCEL_END] <= self.time <= T[SEG_SPEED_CHANGE_END]:
            # in the speed change phase: move it to the acceleration phase to provide room for further changes
            self._set_segment(
                SEG_INIT, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], A[SEG_ACCEL_END], V[SEG_ACCEL_END], P[SEG_ACCEL_END]
            )
            for i in range(SEG_INIT + 1, SEG_ACCEL_END + 1):
                self._copy_segment(i, i + 7)
            for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        elif T[SEG_SPEED_CHANGE_END] < self.time <= T[SEG_CONST]:
            # in the constant speed phase: overwrite the acceleration and speed change phases with the current state
            self._set_segment(
                SEG_INIT,
                CONSTANT_JERK,
                _F0,
                T[SEG_SPEED_CHANGE_END],
                _F0,
                V[SEG_SPEED_CHANGE_END],
                P[SEG_SPEED_CHANGE_END],
            )
            _, _, Vt, Pt = self.get_jerk_accel_vel_pos_at_time(self.time)
            for i in range(SEG_INIT + 1, SEG_SPEED_CHANGE_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, self.time, _F0, Vt, Pt)

        # adjust the INIT and ACCEL segments for new speed
        if (
            self.time <= T[SEG_ACCEL_MAX]
            and _is_positive(T[SEG_ACCEL_MAX] - T[SEG_ACCEL_MAX - 1])
            and self.vel_max < V[SEG_ACCEL_END]
            and _is_positive(A[SEG_ACCEL_MAX])
        ):
            # path has not finished constant positive acceleration segment
            # reduce velocity as close to target velocity as possible
            Vstart = V[SEG_INIT]
            # minimum velocity that can be obtained by shortening SEG_ACCEL_MAX
            Vmin = V[SEG_ACCEL_END] - A[SEG_ACCEL_MAX] * (T[SEG_ACCEL_MAX] - _MAX(self.time, T[SEG_ACCEL_MAX - 1]))

            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, Vstart, self.accel_max, _MAX(Vmin, self.vel_max), Pend * 0.5
            )
            seg = self._add_segments_jerk(SEG_INIT + 1, tj, Jm, t2)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, -Jm, t6)
            A[SEG_ACCEL_END] = _F0  # remove numerical errors

            # add empty speed adjust segments
            for i in range(SEG_ACCEL_END + 1, SEG_CONST + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])

            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, _F0, self.accel_max, _MAX(Vmin, self.vel_max), Pend * 0.5
            )
            seg = self._add_segments_jerk(SEG_CONST + 1, tj, -Jm, t6)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, Jm, t2)
            A[SEG_DECEL_END] = _F0
            V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
            self._stretch_const_segment(Pend)

        # adjust the speed change segments (8 to 14) for new speed: start with empty speed adjust segments
        for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
            self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        if not _is_equal(self.vel_max, V[SEG_ACCEL_END]):
            # add velocity adjustment: the time is taken as distance/max_vel and 8 jerk segments
            L = P[SEG_CONST] - P[SEG_ACCEL_END]
            Jm = tj = t2 = t4 = t6 = _F0
            # ArduPilot writes powf(x, 1/3) with integer division, i.e. powf(x, 0) = 1 (kept as is)
            jerk_time = _MIN(F32(1.0), self.jerk_max * M_PI / (2 * self.snap_max))
            if self.vel_max < V[SEG_ACCEL_END] and jerk_time * 12.0 < L / V[SEG_ACCEL_END]:
                # we have a problem here with small segments
                Jm, tj, t6, t4, t2 = _calculate_path(
                    self.snap_max, self.jerk_max, self.vel_max, self.accel_max, V[SEG_ACCEL_END], L * 0.5
                )
                Jm = -Jm
            elif self.vel_max > V[SEG_ACCEL_END] and L / (jerk_time * 12.0) > V[SEG_ACCEL_END]:
                Vm = _MIN(self.vel_max, L / (jerk_time * 12.0))
                Jm, tj, t2, t4, t6 = _calculate_path(
                    self.snap_max, self.jerk_max, V[SEG_ACCEL_END], self.accel_max, Vm, L * 0.5
                )
            if not _is_zero(Jm) and not _is_negative(t2) and not _is_negative(t4) and not _is_negative(t6):
                seg = self._add_segments_jerk(SEG_ACCEL_END + 1, tj, Jm, t2)
                seg = self._add_segment_const_jerk(seg, t4, _F0)
                seg = self._add_segments_jerk(seg, tj, -Jm, t6)
                A[SEG_SPEED_CHANGE_END] = _F0  # remove numerical errors

        # add deceleration segments
        Vend = _MIN(Vend, V[SEG_SPEED_CHANGE_END])
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)
        if Vend < V[SEG_SPEED_CHANGE_END]:
            Jm, tj, t2, t4, t6 = _calculate_path(
                self.snap_max, self.jerk_max, Vend, self.accel_max, V[SEG_CONST], Pend - P[SEG_CONST]
            )
            seg = self._add_segments_jerk(seg, tj, -Jm, t6)
            seg = self._add_segment_const_jerk(seg, t4, _F0)
            seg = self._add_segments_jerk(seg, tj, Jm, t2)
        else:
            # No deceleration is required
            for i in range(SEG_CONST + 1, SEG_DECEL_END + 1):
                self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_CONST], _F0, V[SEG_CONST], P[SEG_CONST])
        A[SEG_DECEL_END] = _F0
        V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
        self._stretch_const_segment(Pend)

        if not self._valid():
            _internal_error("SCurve::set_speed_max invalid path")
            self.init()

    def _stretch_const_segment(self, length) -> None:
        # "add to constant velocity segment to end at the correct position"
        dP = _MAX(_F0, length - self.end_pos[SEG_DECEL_END])
        t15 = dP / self.end_vel[SEG_CONST]
        for i in range(SEG_CONST, SEG_DECEL_END + 1):
            self.end_time[i] += t15
            self.end_pos[i] += dP

    # SCurve::set_origin_speed_max - returns the speed at the origin (<= speed)
    def set_origin_speed_max(self, speed) -> F32:
        if self.num_segs != SEGMENTS_MAX:
            return _F0  # if path is zero length then start speed must be zero
        if _is_equal(self.end_vel[SEG_INIT], speed):
            return speed  # avoid re-calculating if unnecessary
        Vm = self.end_vel[SEG_ACCEL_END]
        track_length = _v3_length(self.track)
        speed = _MIN(speed, Vm)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, speed, self.accel_max, Vm, track_length * 0.5
        )
        seg = self._add_segment(SEG_INIT, _F0, CONSTANT_JERK, _F0, _F0, speed, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        self.end_accel[SEG_ACCEL_END] = _F0  # remove numerical errors

        # offset acceleration segment if we can't fit it all into half the original length
        T, V, P = self.end_time, self.end_vel, self.end_pos
        dPstart = _MIN(_F0, track_length * 0.5 - P[SEG_ACCEL_END])
        dt = dPstart / V[SEG_ACCEL_END]
        for i in range(SEG_INIT, SEG_ACCEL_END + 1):
            T[i] += dt
            P[i] += dPstart

        # add empty speed change segments and constant speed segment
        for i in range(SEG_ACCEL_END + 1, SEG_SPEED_CHANGE_END + 1):
            self._set_segment(i, CONSTANT_JERK, _F0, T[SEG_ACCEL_END], _F0, V[SEG_ACCEL_END], P[SEG_ACCEL_END])
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, _F0, self.accel_max, V[SEG_CONST], track_length * 0.5
        )
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        self.end_accel[SEG_DECEL_END] = _F0
        V[SEG_DECEL_END] = _MAX(_F0, V[SEG_DECEL_END])
        self._stretch_const_segment(track_length)

        if not self._valid():
            _internal_error("SCurve::set_origin_speed_max invalid path")
            self.init()
            return _F0
        return speed

    # SCurve::set_destination_speed_max
    def set_destination_speed_max(self, speed) -> None:
        if self.num_segs != SEGMENTS_MAX:
            return  # if path is zero length then all speeds must be zero
        if _is_equal(self.end_vel[SEGMENTS_MAX - 1], speed):
            return  # avoid re-calculating if unnecessary
        Vm = self.end_vel[SEG_CONST]
        track_length = _v3_length(self.track)
        speed = _MIN(speed, Vm)

        Jm, tj, t2, t4, t6 = _calculate_path(
            self.snap_max, self.jerk_max, speed, self.accel_max, Vm, track_length * 0.5
        )
        seg = self._add_segment_const_jerk(SEG_CONST, _F0, _F0)
        seg = self._add_segments_jerk(seg, tj, -Jm, t6)
        seg = self._add_segment_const_jerk(seg, t4, _F0)
        seg = self._add_segments_jerk(seg, tj, Jm, t2)
        self.end_accel[SEG_DECEL_END] = _F0
        self.end_vel[SEG_DECEL_END] = _MAX(_F0, self.end_vel[SEG_DECEL_END])
        self._stretch_const_segment(track_length)

        if not self._valid():
            _internal_error("SCurve::set_destination_speed_max invalid path")
            self.init()

    # SCurve::advance_target_along_track
    def advance_target_along_track(
        self, prev_leg: SCurve, next_leg: SCurve, wp_radius, accel_corner, fast_waypoint: bool, dt, target: list | None
    ) -> bool:
        """Advance this leg (and the tail of prev_leg / head of next_leg) by dt; True once past the corner apex.

        target: [pos(3), vel(3), accel(3)], set to this leg's origin, 0, 0, is updated in place.  With None
        only the legs' times advance (the model samples the target at its output rate, see _WPNav.target_at).
        """
        prev_leg._move_to_pos_vel_accel(dt, target)
        self._move_from_pos_vel_accel(dt, target)
        s_finished = self.finished()

        # check for change of leg on fast waypoint
        time_to_destination = self.get_time_remaining()
        if (
            fast_waypoint
            and _is_zero(next_leg.time)  # the next leg has not started
            and self.time >= self.time_decel_start()  # the current leg has started the deceleration phase
            and self.get_time_remaining() <= next_leg.time_accel_end()  # ... and ends before the next one accelerated
        ):
            # Calculate the position, velocity and acceleration at the turn mid point
            turn = [-self.track[0], -self.track[1], -self.track[2], _F0, _F0, _F0, _F0, _F0, _F0]
            self._move_from_time_pos_vel_accel(self.time + time_to_destination * 0.5, turn)
            next_leg._move_from_time_pos_vel_accel(time_to_destination * 0.5, turn)
            speed_min = _MIN(self.vel_max, next_leg.vel_max)
            accel_z_lim = _MIN(self.accel_z_max, next_leg.accel_z_max)
            if (
                _v3_length(turn[0:3]) < wp_radius  # the turn mid point is within the waypoint radius
                and _v3_length(turn[3:6]) < speed_min  # the speed there is less than the minimum speed
                and _v2_length(turn[6], turn[7]) < accel_corner  # horizontal accel below the corner acceleration
                and abs(turn[8]) < accel_z_lim  # vertical accel below the maximum vertical acceleration
            ):
                next_leg._move_from_pos_vel_accel(dt, target)
        elif not _is_zero(next_leg.time):
            next_leg._move_from_pos_vel_accel(dt, target)
            if next_leg.time >= self.get_time_remaining():
                # consider the current leg finished when we have passed half way through the turn between legs
                s_finished = True
        return s_finished

    # SCurve::finished - time has reached the end of the sequence (or, in float32, the position has)
    def finished(self) -> bool:
        return self.time >= self.time_end() or self.position_sq >= _v3_length_squared(self.track)

    # SCurve::move_from_pos_vel_accel - advance time, add pos/vel/accel relative to the origin
    def _move_from_pos_vel_accel(self, dt, target: list | None) -> None:
        self._advance_time(dt)
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(self.time)
        self.position_sq = p * p
        if target is not None:
            self._accumulate(target, p, v, a)

    # SCurve::move_to_pos_vel_accel - advance time, add pos/vel/accel relative to the destination
    def _move_to_pos_vel_accel(self, dt, target: list | None) -> None:
        self._advance_time(dt)
        if target is None:
            return  # nothing reads the previous leg's position_sq: skip the evaluation
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(self.time)
        self.position_sq = p * p
        self._accumulate(target, p, v, a)
        target[0] -= self.track[0]
        target[1] -= self.track[1]
        target[2] -= self.track[2]

    # SCurve::move_from_time_pos_vel_accel
    def _move_from_time_pos_vel_accel(self, time_now, target: list) -> None:
        _, a, v, p = self.get_jerk_accel_vel_pos_at_time(time_now)
        self._accumulate(target, p, v, a)

    def _accumulate(self, target: list, p, v, a) -> None:
        # pos += delta_unit * P; vel += delta_unit * V; accel += delta_unit * A
        ux, uy, uz = self.delta_unit
        target[0] += ux * p
        target[1] += uy * p
        target[2] += uz * p
        target[3] += ux * v
        target[4] += uy * v
        target[5] += uz * v
        target[6] += ux * a
        target[7] += uy * a
        target[8] += uz * a

    def time_end(self) -> F32:
        return self.end_time[SEG_DECEL_END] if self.num_segs == SEGMENTS_MAX else _F0

    def get_time_remaining(self) -> F32:
        return self.end_time[SEG_DECEL_END] - self.time if self.num_segs == SEGMENTS_MAX else _F0

    def time_accel_end(self) -> F32:
        return self.end_time[SEG_ACCEL_END] if self.num_segs == SEGMENTS_MAX else _F0

    def time_decel_start(self) -> F32:
        return self.end_time[SEG_DECEL_START] if self.num_segs == SEGMENTS_MAX else _F0

    def _advance_time(self, dt) -> None:
        self.time = _MIN(self.time + dt, self.time_end())

    # SCurve::get_jerk_accel_vel_pos_at_time
    def get_jerk_accel_vel_pos_at_time(self, time_now) -> tuple[F32, F32, F32, F32]:
        """(jerk, accel, vel, pos) along the track at time_now: the closed form of the active segment."""
        if self.num_segs != SEGMENTS_MAX:
            return _F0, _F0, _F0, _F0
        # the active segment is the first whose end_time is after time_now (end times never decrease)
        pnt = bisect_right(self.end_time, time_now)
        if pnt == 0 or pnt == SEGMENTS_MAX:
            i = 0 if pnt == 0 else SEGMENTS_MAX - 1
            jtype, Jm, tj = CONSTANT_JERK, _F0, _F0
            T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        else:
            jtype, Jm = self.seg_type[pnt], self.jerk_ref[pnt]
            T0 = self.end_time[pnt - 1]
            tj = self.end_time[pnt] - T0
            A0, V0, P0 = self.end_accel[pnt - 1], self.end_vel[pnt - 1], self.end_pos[pnt - 1]
        t = time_now - T0
        if jtype == CONSTANT_JERK:
            j, a, v, p = _javp_const_jerk(t, Jm, A0, V0, P0)
        elif jtype == POSITIVE_JERK:
            j, a, v, p = _javp_incr_jerk(t, tj, Jm, A0, V0, P0)
        else:
            j, a, v, p = _javp_decr_jerk(t, tj, Jm, A0, V0, P0)
        return j, a, v, _MAX(_F0, p)

    # --- segment builders ---

    def _set_segment(self, i: int, seg_type: int, jerk_ref, end_time, end_accel, end_vel, end_pos) -> None:
        self.seg_type[i] = seg_type
        self.jerk_ref[i] = jerk_ref
        self.end_time[i] = end_time
        self.end_accel[i] = end_accel
        self.end_vel[i] = end_vel
        self.end_pos[i] = end_pos

    def _copy_segment(self, dst: int, src: int) -> None:
        self._set_segment(
            dst,
            self.seg_type[src],
            self.jerk_ref[src],
            self.end_time[src],
            self.end_accel[src],
            self.end_vel[src],
            self.end_pos[src],
        )

    # SCurve::add_segment (returns the incremented index, which C++ passes by reference)
    def _add_segment(self, index: int, end_time, seg_type: int, jerk_ref, end_accel, end_vel, end_pos) -> int:
        self._set_segment(index, seg_type, jerk_ref, end_time, end_accel, end_vel, end_pos)
        return index + 1

    # SCurve::add_segments_jerk - three segments forming a jerk profile
    def _add_segments_jerk(self, index: int, tj, Jm, Tcj) -> int:
        index = self._add_segment_incr_jerk(index, tj, Jm)
        index = self._add_segment_const_jerk(index, Tcj, Jm)
        return self._add_segment_decr_jerk(index, tj, Jm)

    def _copy_previous(self, index: int, jerk_ref) -> int:
        # "if no time increase copy previous segment"
        i = index - 1
        return self._add_segment(
            index, self.end_time[i], CONSTANT_JERK, jerk_ref, self.end_accel[i], self.end_vel[i], self.end_pos[i]
        )

    # SCurve::add_segment_const_jerk
    def _add_segment_const_jerk(self, index: int, tj, J0) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, J0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        T = T0 + tj
        A = A0 + J0 * tj
        V = V0 + A0 * tj + 0.5 * J0 * (tj * tj)
        P = P0 + V0 * tj + 0.5 * A0 * (tj * tj) + (1.0 / 6.0) * J0 * _powf(tj, 3.0)
        return self._add_segment(index, T, CONSTANT_JERK, J0, A, V, P)

    # SCurve::add_segment_incr_jerk (raised cosine)
    def _add_segment_incr_jerk(self, index: int, tj, Jm) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, _F0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        Beta = M_PI / tj
        Alpha = Jm * 0.5
        AT = Alpha * tj
        VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
        PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * _powf(tj, 3.0))
        T = T0 + tj
        A = A0 + AT
        V = V0 + A0 * tj + VT
        P = P0 + V0 * tj + 0.5 * A0 * (tj * tj) + PT
        return self._add_segment(index, T, POSITIVE_JERK, Jm, A, V, P)

    # SCurve::add_segment_decr_jerk (raised cosine)
    def _add_segment_decr_jerk(self, index: int, tj, Jm) -> int:
        if not _is_positive(tj):
            return self._copy_previous(index, _F0)
        i = index - 1
        T0, A0, V0, P0 = self.end_time[i], self.end_accel[i], self.end_vel[i], self.end_pos[i]
        Beta = M_PI / tj
        Alpha = Jm * 0.5
        AT = Alpha * tj
        VT = Alpha * ((tj * tj) * 0.5 - 2.0 / (Beta * Beta))
        PT = Alpha * ((-1.0 / (Beta * Beta)) * tj + (1.0 / 6.0) * _powf(tj, 3.0))
        A2T = Jm * tj
        V2T = Jm * (tj * tj)
        P2T = Alpha * ((-1.0 / (Beta * Beta)) * 2.0 * tj + (4.0 / 3.0) * _powf(tj, 3.0))
        T = T0 + tj
        A = (A0 - AT) + A2T
        V = (V0 - VT) + (A0 - AT) * tj + V2T
        P = (P0 - PT) + (V0 - VT) * tj + 0.5 * (A0 - AT) * (tj * tj) + P2T
        return self._add_segment(index, T, NEGATIVE_JERK, Jm, A, V, P)

    # SCurve::add_segments - the 23 segments of a path of length L from rest to rest:
    # 1 initial, 7 acceleration, 7 speed change, 1 constant velocity, 7 deceleration
    def _add_segments(self, L) -> None:
        if _is_zero(L):
            return
        Jm, tj, t2, t4, t6 = _calculate_path(self.snap_max, self.jerk_max, _F0, self.accel_max, self.vel_max, L * 0.5)
        n = self._add_segments_jerk(self.num_segs, tj, Jm, t2)
        n = self._add_segment_const_jerk(n, t4, _F0)
        n = self._add_segments_jerk(n, tj, -Jm, t6)
        self.end_accel[SEG_ACCEL_END] = _F0  # remove numerical errors
        for _ in range(7):  # empty speed adjust segments
            n = self._add_segment_const_jerk(n, _F0, _F0)
        t15 = _MAX(_F0, (L - 2.0 * self.end_pos[SEG_SPEED_CHANGE_END]) / self.end_vel[SEG_SPEED_CHANGE_END])
        n = self._add_segment_const_jerk(n, t15, _F0)
        n = self._add_segments_jerk(n, tj, -Jm, t6)
        n = self._add_segment_const_jerk(n, t4, _F0)
        n = self._add_segments_jerk(n, tj, Jm, t2)
        self.num_segs = n
        self.end_accel[SEG_DECEL_END] = _F0
        self.end_vel[SEG_DECEL_END] = _F0

    # SCurve::set_kinematic_limits
    def _set_kinematic_limits(self, direction, speed_xy, speed_up, speed_down, accel_xy, accel_z) -> None:
        speed_xy, speed_up, speed_down = abs(F32(speed_xy)), abs(F32(speed_up)), abs(F32(speed_down))
        accel_xy, accel_z = abs(F32(accel_xy)), abs(F32(accel_z))
        self.vel_max = _kinematic_limit(direction, speed_xy, speed_up, speed_down)
        self.accel_max = _kinematic_limit(direction, accel_xy, accel_z, accel_z)
        self.accel_z_max = accel_z

    # SCurve::valid - identify and protect against code errors
    def _valid(self) -> bool:
        if self.num_segs != SEGMENTS_MAX:
            return False
        for i in range(self.num_segs):
            # jerk_ref should be finite; time, accel, vel and pos should be finite and vel not negative
            if not (
                _is_finite(self.jerk_ref[i])
                and _is_finite(self.end_time[i])
                and _is_finite(self.end_accel[i])
                and _is_finite(self.end_vel[i])
                and not _is_negative(self.end_vel[i])
                and _is_finite(self.end_pos[i])
            ):
                return False
            # time and pos should be increasing
            if i >= 1 and (
                _is_negative(self.end_time[i] - self.end_time[i - 1])
                or _is_negative(self.end_pos[i] - self.end_pos[i - 1])
            ):
                return False
        # last segment should have zero acceleration
        return _is_zero(self.end_accel[self.num_segs - 1])
