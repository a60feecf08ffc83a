"""The simulated SDH2: two opposed fingers and an object in a pymunk space.

With :mod:`~tactile_cli.plant.engine` (the calls the physics loops use), the only module of
the project that imports pymunk. It exposes what a real hand exposes, through
named methods: :meth:`Plant.measure` (joint angles and tactile counts), :meth:`Plant.command`
(target joint angles) and :meth:`Plant.advance` (let the servos move for a while). Ground
truth (:meth:`Plant.truth`) is for recordings and evaluation only.

Compliance (the paper needs "some compliance in the fingertip surfaces"): every joint is a
series-elastic, torque-limited position servo. The motor follows the commanded angle along a
smooth ramp; a torsional spring of stiffness ``joint_stiffness`` (with damping) couples it to
the link; the motor stalls when the spring torque reaches the joint's torque limit. The
joint encoders read the motor side, as the SDH2's do, so the compliance (spring deflection)
is not seen by the kinematics: like rubber on a rigid finger, it lets the commanded contact
distance be shorter than the object and so produce a grasp force. The default stiffnesses
(proximal 40 N m/rad, distal 8 N m/rad) give each finger about 2 N/mm along the grasp line
and the grasp (two fingers in series) about 1 N/mm (measured by ``tests/plant/test_plant.py``).

What differs between the plant profiles (:mod:`~tactile_cli.plant.profiles`) the plant asks
its profile: whether a finger's pad surface is a body of its own on a groove along the pad
normal, held by a stiffening, hysteretic spring (``sdh2``,
:class:`~tactile_cli.plant.sdh2.rubber.PadRubber`), and the loop that moves the servos, steps
the physics and reads the pads (:class:`~tactile_cli.plant.ideal.loop.IdealLoop`: smooth servo
ramps and noise-and-floor texels; :class:`~tactile_cli.plant.sdh2.loop.SDH2Loop`: the SDH2's
restarted synchronous moves and the DSA pads on their own frame clock, :meth:`Plant.measure`
pairing the encoders with the latest complete frame).

The loops step the space through :class:`~tactile_cli.plant.engine.Engine` (the one module that
touches pymunk's internals): the same Chipmunk calls as the pymunk-level methods here
(:meth:`_Finger.drive`, :meth:`_Finger.update_rubber`, :meth:`Plant.pad_contacts`), which stay
the readable reference of the model (``tests/plant/test_plant_engine.py`` runs both side by
side, bit for bit).

Pymunk angles are counter-clockwise; finger joint angles are positive closing, so for f1
(closing clockwise) ``q = -angle`` and for f2 ``q = +angle`` (``q = -sigma * angle``).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from ..model.hand import FINGER_SIGN, HandGeometry, link_points_w, pad_profile
from ..model.objects import ObjectSpec
from ..model.pad import PadLayout
from ..model.records import Measurement, TruthRecord
from .engine import Engine
from .profiles import profile_for
from .sdh2.rubber import RUBBER_SPRING_M, PadRubber, rest_length

FINGER_GROUP = 1


def new_space(params) -> pymunk.Space:
    """A space set up for SI units (the pymunk defaults assume pixels)."""
    space = pymunk.Space()
    space.gravity = params.gravity_m_s2  # on the fingers too: the servos hold them (encoders do not see the sag)
    space.iterations = params.solver_iterations
    space.collision_slop = 1e-5
    if hasattr(pymunk, "SolverMode"):
        space.solver_mode = pymunk.SolverMode.BASELINE  # explicit: the default may change
    return space


class _Finger:
    """Bodies, springs and motor state of one finger."""

    def __init__(self, space, geom: HandGeometry, params, finger: int, q0, rubber: bool):
        self.finger = finger
        self.sigma = sigma = FINGER_SIGN[finger]
        base = tuple(geom.base_w(finger))
        pts = link_points_w(geom, finger, q0)
        m1, m2 = params.link_mass_kg
        w = params.link_width_m
        # proximal link: local frame = W at angle 0, origin at the base joint
        self.prox = pymunk.Body(m1, pymunk.moment_for_box(m1, (w, geom.l1_m)))
        self.prox.position = base
        self.prox.center_of_gravity = (0.0, geom.l1_m / 2)
        self.prox.angle = -sigma * q0[0]
        box = pymunk.Poly(self.prox, [(-w / 2, 0.006), (w / 2, 0.006), (w / 2, geom.l1_m - 0.006), (-w / 2, geom.l1_m - 0.006)])
        # distal link: origin at the distal joint; link frame (x along, y to the grasp side)
        # maps to body-local (sigma * y, x)
        s = np.concatenate([np.linspace(-geom.flat_x0_m, 0.0, 4), np.linspace(0.0, geom.pad_length_m, 120)[1:]])
        surf, _, _ = pad_profile(geom, s)
        back_y = -0.010
        poly = [(sigma * y, x) for x, y in surf] + [(sigma * back_y, float(surf[-1, 0])), (sigma * back_y, 0.0)]
        m_pad = params.pad_mass_kg if rubber else 0.0
        self.dist = pymunk.Body(m2 - m_pad, pymunk.moment_for_poly(m2 - m_pad, poly))
        self.dist.position = tuple(pts[1])
        self.dist.angle = -sigma * (q0[0] + q0[1])
        # the pad surface: on the distal body itself, or (sdh2) on a body held by the rubber
        self.surface = pymunk.Body(m_pad, pymunk.moment_for_poly(m_pad, poly)) if rubber else self.dist
        if rubber:
            self.surface.position, self.surface.angle = self.dist.position, self.dist.angle
        self.pad_shape = pymunk.Poly(self.surface, poly)
        # the distal body's centre of gravity is the polygon centroid
        self.dist.center_of_gravity = self.pad_shape.center_of_gravity
        self.surface.center_of_gravity = self.pad_shape.center_of_gravity
        for shape in (box, self.pad_shape):
            shape.friction = params.friction
            shape.filter = pymunk.ShapeFilter(group=FINGER_GROUP)
        static = space.static_body
        k1, k2 = params.joint_stiffness_nm_per_rad
        d1, d2 = params.joint_damping_nms_per_rad
        # rest angle of a DampedRotarySpring is on a.angle - b.angle = sigma * q
        # Chipmunk's spring damping is implicit (stable for any value); it acts on the
        # bodies' own inertia, so its coefficients are smaller than a joint-level damper's.
        self.spring1 = pymunk.DampedRotarySpring(static, self.prox, sigma * q0[0], k1, d1)
        self.spring2 = pymunk.DampedRotarySpring(self.prox, self.dist, sigma * q0[1], k2, d2)
        lo1, hi1 = geom.proximal_limits_rad
        lo2, hi2 = geom.distal_limits_rad
        # limits are on b.angle - a.angle = -sigma * q
        lim1 = (-hi1, -lo1) if sigma > 0 else (lo1, hi1)
        lim2 = (-hi2, -lo2) if sigma > 0 else (lo2, hi2)
        space.add(
            self.prox, self.dist, box, *((self.surface,) if rubber else ()), self.pad_shape,
            pymunk.PivotJoint(static, self.prox, base),
            pymunk.PivotJoint(self.prox, self.dist, tuple(pts[1])),
            pymunk.RotaryLimitJoint(static, self.prox, *lim1),
            pymunk.RotaryLimitJoint(self.prox, self.dist, *lim2),
            self.spring1, self.spring2,
        )
        self.rubber = None
        if rubber:
            self._add_rubber(space, geom, params)
        for c in space.constraints:
            if isinstance(c, (pymunk.PivotJoint, pymunk.RotaryLimitJoint)):
                c.collide_bodies = False
        self.stiffness = (k1, k2)
        self.torque_limit = params.torque_limit_nm
        self.motor = np.array(q0, dtype=float)

    def _add_rubber(self, space, geom: HandGeometry, params) -> None:
        """The pad surface body on a groove along the pad normal (link y), sprung by the rubber."""
        sigma, x0, y0 = self.sigma, geom.flat_x1_m, geom.pad_y_m
        local = lambda x, y: (sigma * y, x)  # noqa: E731 - link frame -> body-local
        self.rubber = PadRubber(params.pad_stiffness_n_per_m, params.pad_exponent, params.pad_hysteresis,
                                params.pad_hysteresis_width, params.pad_max_stiffness_n_per_m)
        k0, _ = self.rubber.update(0.0)
        self.rubber_spring = pymunk.DampedSpring(self.dist, self.surface, local(x0, y0 - RUBBER_SPRING_M),
                                                 local(x0, y0), RUBBER_SPRING_M, k0, params.pad_damping_ns_per_m)
        space.add(pymunk.GrooveJoint(self.dist, self.surface, local(x0, y0),
                                                   local(x0, y0 - params.pad_travel_m), local(x0, y0)),
                  pymunk.GearJoint(self.dist, self.surface, 0.0, 1.0), self.rubber_spring)

    def compression(self) -> float:
        """Rubber compression (m): how far the pad surface sits into the finger."""
        if self.rubber is None:
            return 0.0
        return -self.sigma * self.dist.world_to_local(self.surface.position).x

    def update_rubber(self) -> None:
        """Re-linearise the rubber spring at its current compression (and move along its loop)."""
        delta = self.compression()
        k, force = self.rubber.update(delta)
        spring = self.rubber_spring
        spring.stiffness = k
        spring.rest_length = rest_length(RUBBER_SPRING_M, max(delta, 0.0), k, force)

    def link_angles(self) -> tuple[float, float]:
        """True joint angles of the links (rad), positive closing."""
        a1, a2 = self.prox.angle, self.dist.angle
        return -self.sigma * a1, -self.sigma * (a2 - a1)

    def drive(self, q_motor0, q_motor1) -> None:
        """Set the motor positions, stalling each at its torque limit."""
        q1, q2 = self.link_angles()
        k1, k2 = self.stiffness
        t1, t2 = self.torque_limit
        q_motor0 = min(max(q_motor0, q1 - t1 / k1), q1 + t1 / k1)
        q_motor1 = min(max(q_motor1, q2 - t2 / k2), q2 + t2 / k2)
        self.motor[0], self.motor[1] = q_motor0, q_motor1
        self.spring1.rest_angle = self.sigma * q_motor0
        self.spring2.rest_angle = self.sigma * q_motor1


class Plant:
    """The SDH2 fingers f1/f2 and one object, with the profile's servos and sensor.

    Parameters
    ----------
    params, sensor : one plant profile's parameter objects
        (:mod:`~tactile_cli.plant.profiles`; ValueError for a mixture). The profile builds
        the fingers (with or without pad rubber) and makes the loop that moves, steps and
        reads them.
    q_open : array (4,)
        Initial joint angles (open hand), rad.
    object_pose : (x_m, y_m, angle_rad)
        Initial pose of the object in W; it is held there by a temporary support until
        :meth:`release_object`.
    """

    #: :meth:`truth` gives the true contacts and the outline's radius there (the oracle ablation needs them)
    has_truth = True

    def __init__(self, geom: HandGeometry, params, layout: PadLayout, sensor, spec: ObjectSpec, q_open, object_pose,
                 rng: np.random.Generator):
        self.profile = profile_for(params, sensor)
        if self.profile is None:
            raise ValueError(f"plant {type(params).__name__} and sensor {type(sensor).__name__} are not one profile")
        self.geom, self.params, self.layout, self.sensor, self.spec = geom, params, layout, sensor, spec
        self.rng = rng
        self.space = new_space(params)
        q_open = np.asarray(q_open, dtype=float)
        rubber = self.profile.rubber
        self.fingers = (_Finger(self.space, geom, params, 0, q_open[0:2], rubber),
                        _Finger(self.space, geom, params, 1, q_open[2:4], rubber))
        self.obj, self.obj_shape = self._make_object(spec, object_pose)
        self.support = [
            pymunk.PivotJoint(self.space.static_body, self.obj, tuple(object_pose[:2])),
            pymunk.GearJoint(self.space.static_body, self.obj, float(object_pose[2]), 1.0),
        ]
        self.space.add(*self.support)
        self.time_ns = 0
        self._steps = 0
        self.engine = Engine(self.space, self.fingers, self.obj, self.obj_shape, params.dt_s, geom)
        self.loop = self.profile.loop(self, q_open)

    def _make_object(self, spec: ObjectSpec, pose):
        if spec.kind == "circle":
            moment = pymunk.moment_for_circle(spec.mass_kg, 0.0, spec.width_m / 2)
            body = pymunk.Body(spec.mass_kg, moment)
            shape = pymunk.Circle(body, spec.width_m / 2)
        elif spec.kind == "rounded-rectangle":
            r = spec.corner_radius_m
            size = (spec.width_m - 2 * r, spec.height_m - 2 * r)
            moment = pymunk.moment_for_box(spec.mass_kg, (spec.width_m, spec.height_m))
            body = pymunk.Body(spec.mass_kg, moment)
            shape = pymunk.Poly.create_box(body, size, radius=r)
        else:
            verts = [tuple(v) for v in spec.outline(256)]
            moment = pymunk.moment_for_poly(spec.mass_kg, verts)
            body = pymunk.Body(spec.mass_kg, moment)
            shape = pymunk.Poly(body, verts)
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        # Chipmunk's contact friction is the product of both shapes' coefficients: the
        # fingers carry the plant's pad-object coefficient, the object 1, so that the
        # product is the coefficient itself
        shape.friction = 1.0
        self.space.add(body, shape)
        return body, shape

    # --- what the hand does ----------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self._steps * self.params.dt_s

    def command(self, q_target, stop_first: bool = True) -> None:
        """Start moving the motors towards ``q_target`` (rad, 4,), as the profile's servos do.

        ``ideal``: along a smooth ramp. ``sdh2``: with ``stop_first`` (the controller's
        commands, as the ROS driver sends them) the running move is stopped where the axes
        are and a new synchronous move starts from rest after the restart delay; without
        it (the blind grasp) a smoothstep move starts at once.
        """
        self.loop.command(q_target, stop_first)

    def advance(self, duration_s: float | None = None) -> None:
        """Let the physics run (default: one motion time) with the servos tracking their move."""
        dt = self.params.dt_s
        n = self.params.steps_per_motion if duration_s is None else max(1, int(round(duration_s / dt)))
        self.loop.advance(n)
        self._steps += n
        self.time_ns += int(round(n * dt * 1e9))

    def set_torque_share(self, share: float) -> None:
        """Scale the motors' torque limits (a lower motor current, as in a grip), 0 < share <= 1."""
        for f in self.fingers:
            f.torque_limit = tuple(share * t for t in self.params.torque_limit_nm)

    def release_object(self) -> None:
        """Remove the temporary support: from now on friction alone holds the object."""
        if self.support:
            self.space.remove(*self.support)
            self.support = []

    @property
    def steps(self) -> int:
        return self._steps

    # --- what the hand measures ----------------------------------------------------------
    def joints_motor(self) -> np.ndarray:
        """Motor-side axis angles, rad, (4,) (exact)."""
        return np.concatenate([self.fingers[0].motor, self.fingers[1].motor])

    def joints(self) -> np.ndarray:
        """Encoder readings (motor side), rad, (4,), rounded to the profile's encoder resolution."""
        q = self.joints_motor()
        res = self.loop.encoder_resolution_rad
        return np.rint(q / res) * res if res > 0 else q  # np.round to 0 decimals

    def pad_contacts(self, finger: int):
        """Physical contacts of a distal pad with the object, [(s_m, force_n, (x_m, y_m)), ...],
        read through pymunk's arbiters (the reference of :meth:`Engine.contacts`)."""
        return self.engine.public_readers[finger].read()

    def measure(self) -> Measurement:
        """Joint encoders and both distal tactile frames (noise from the plant's generator).

        ``sdh2``: the latest complete DSA frame, stamped with its own time."""
        return self.loop.measure()

    # --- ground truth (evaluation only) -------------------------------------------------
    def object_pose(self) -> np.ndarray:
        eng = self.engine
        p = eng.position(eng.obj)
        return np.array([p.x, p.y, eng.angle(eng.obj)])

    def finite(self) -> bool:
        """Whether the object's pose and the links' joint angles are finite (the physics has not diverged)."""
        eng = self.engine
        isfinite, angle, body = math.isfinite, eng.angle, eng.obj
        p = eng.position(body)
        if not (isfinite(p.x) and isfinite(p.y) and isfinite(angle(body))):
            return False
        for prox, dist, *_ in self.engine.fingers:
            a1, a2 = angle(prox), angle(dist)
            if not (isfinite(a1) and isfinite(a2 - a1)):  # the link angles, -sigma a1 and -sigma (a2 - a1)
                return False
        return True

    def truth(self) -> TruthRecord:
        pose = self.object_pose()
        nan = math.nan
        contact, radius, force = [[nan, nan], [nan, nan]], [nan, nan], [0.0, 0.0]
        to_local, obj = self.engine.world_to_local, self.engine.obj
        for i in range(2):
            cs = self.loop.truth_contacts(i)
            if not cs:
                continue
            if len(cs) <= 2:  # numpy's sums of one or two terms, written out
                (_, f0, (x0, y0)), *rest = cs
                x, y, total = f0 * x0, f0 * y0, f0
                for _, f1, (x1, y1) in rest:
                    x, y, total = x + f1 * x1, y + f1 * y1, total + f1
                point = (x / total, y / total)
            else:
                f = np.array([c[1] for c in cs])
                pts = np.array([c[2] for c in cs])
                point, total = tuple((f[:, None] * pts).sum(axis=0) / f.sum()), f.sum()
            contact[i] = [float(point[0]), float(point[1])]
            force[i] = float(total)
            local = to_local(obj, (contact[i][0], contact[i][1]))
            radius[i] = float(self.spec.local_radius_m((local.x, local.y)))
        return TruthRecord(self.time_ns, pose, np.array(contact), np.array(radius), np.array(force))

    def link_angles(self) -> np.ndarray:
        return np.array([*self.fingers[0].link_angles(), *self.fingers[1].link_angles()])
