"""The recording format: topics, message types and their definitions, field layouts.

The public contract of a recording (the README documents it, "Recording format"), format
version 2. Topics and types (one message per sample or iteration):

=========================  ================================  ==========================
topic                      type                              record
=========================  ================================  ==========================
``/joint_states``          ``sensor_msgs/msg/JointState``    :class:`Measurement`
``/tactile_data``          ``schunk_sdh/msg/TactileSensor``  :class:`Measurement`
``/manipulation/step``     ``tactile_msgs/msg/ManipulationStep``  :class:`StepRecord`
``/truth/object_pose``     ``geometry_msgs/msg/Pose2D``      :class:`TruthRecord`
``/truth/contacts``        ``tactile_msgs/msg/TruthContacts``     :class:`TruthRecord`
``/manipulation/timing``   ``tactile_msgs/msg/IterationTiming``   :class:`TimingRecord`
=========================  ================================  ==========================

Laid out as the public Schunk SDH ROS driver publishes them (ipa320/schunk_modular_robotics,
``schunk_sdh/ros/src/sdh.cpp``): ``/joint_states`` carries the 7 SDH2 joints in the
driver's order (:data:`DRIVER_JOINT_ORDER`; knuckle at pi/2, the opposed pose; thumb at 0),
positions and velocities, and after each one a second message at the same stamp holding
only the mimic joint ``sdh_finger_21_joint``. ``/tactile_data`` carries the 6 DSA matrices
in the driver's published order: ids 0/1 the thumb's proximal/distal pads, 2/3 those of
``sdh_finger_1x`` (f1), 4/5 those of ``sdh_finger_2x`` (f2); proximal 6 x 14, distal 6 x 13,
raw counts, index ``y * cells_x + x``; only matrices 3 and 5 (the distal pads of f1 and f2)
hold data. Format version 1 had the raw DSA numbering (f1's distal pad = matrix 1) and
only the 7-joint message; :data:`V1_PADS`.

Stamps: every message's header stamp is when it was measured; the MCAP log time is the
stamp of the sample it belongs to (so a tactile frame taken before its joint reading, on the
sensor's own clock, has its own header stamp and the joint state's log time: the reader
pairs them exactly as the controller did). ``Pose2D`` has no header: its stamp is the MCAP
log time. Arrays of the step and truth messages are flattened row-major; per-finger fields
are arrays of 2 (f1, f2). Times are integer nanoseconds. Metadata records:
:mod:`tactile_cli.recording.metadata`.
"""

from __future__ import annotations

import math

from ..model.records import JOINT_NAMES, KNUCKLE_JOINT, THUMB_JOINTS

FORMAT_VERSION = "3"
#: format versions this reader understands (1: the raw DSA matrix numbering; 2: the driver's
#: numbering; 3: a ``tactile.status`` with every key, and the ``tactile.platform`` record)
READABLE_VERSIONS = ("1", "2", "3")

TOPIC_JOINTS = "/joint_states"
TOPIC_TACTILE = "/tactile_data"
TOPIC_STEP = "/manipulation/step"
TOPIC_POSE = "/truth/object_pose"
TOPIC_CONTACTS = "/truth/contacts"
TOPIC_TIMING = "/manipulation/timing"

#: Order of the joints in the driver's ``/joint_states`` (``sdh.cpp``, ``updateSdh``), written so.
DRIVER_JOINT_ORDER = (KNUCKLE_JOINT, *THUMB_JOINTS, *JOINT_NAMES)
#: The coupled joint the driver publishes alone after each joint state (= the knuckle).
MIMIC_JOINT = "sdh_finger_21_joint"
#: Format version 1's joint order.
ALL_JOINT_NAMES = (KNUCKLE_JOINT, *JOINT_NAMES, *THUMB_JOINTS)
KNUCKLE_OPPOSED_RAD = math.pi / 2

#: Tactile matrix ids of the distal pads of f1 and f2 as the driver publishes them
#: (``dsa_reorder = {2, 3, 4, 5, 0, 1}``); their size (cells_x, cells_y).
MATRIX_F1_DISTAL = 3
MATRIX_F2_DISTAL = 5
DRIVER_PADS = (MATRIX_F1_DISTAL, MATRIX_F2_DISTAL)
#: The distal pads in format version 1 (raw DSA numbering).
V1_PADS = (1, 5)
#: What each published matrix is.
MATRIX_NAMES = ("thumb proximal", "thumb distal", "f1 proximal", "f1 distal", "f2 proximal", "f2 distal")
#: What each matrix was in format version 1 (the raw DSA numbering as this tool used it).
V1_MATRIX_NAMES = ("f1 proximal", "f1 distal", "thumb proximal", "thumb distal", "f2 proximal", "f2 distal")
DISTAL_CELLS = (6, 13)
PROXIMAL_CELLS = (6, 14)

# --- ROS 2 message definitions (concatenated with their dependencies, as ROS 2 does) ---

SEP = "\n" + "=" * 80 + "\n"
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"

TYPE_JOINT_STATE = "sensor_msgs/msg/JointState"
TYPE_TACTILE = "schunk_sdh/msg/TactileSensor"
TYPE_POSE2D = "geometry_msgs/msg/Pose2D"
TYPE_STEP = "tactile_msgs/msg/ManipulationStep"
TYPE_CONTACTS = "tactile_msgs/msg/TruthContacts"
TYPE_TIMING = "tactile_msgs/msg/IterationTiming"

MSGDEFS: dict[str, str] = {
    TYPE_JOINT_STATE: SEP.join([
        "std_msgs/Header header\nstring[] name\nfloat64[] position\n"
        "float64[] velocity\nfloat64[] effort\n",
        HEADER,
        TIME,
    ]),
    TYPE_TACTILE: SEP.join([
        "std_msgs/Header header\nschunk_sdh/TactileMatrix[] tactile_matrix\n",
        HEADER,
        TIME,
        "MSG: schunk_sdh/TactileMatrix\n"
        "uint32 matrix_id  # published order: 0/1 thumb, 2/3 sdh_finger_1x, 4/5 sdh_finger_2x (proximal/distal)\n"
        "int16 cells_x\nint16 cells_y\n"
        "int16[] tactile_array  # raw counts, index y * cells_x + x\n",
    ]),
    TYPE_POSE2D: "float64 x\nfloat64 y\nfloat64 theta\n",
    TYPE_STEP: SEP.join([
        """\
# The controller's record of iteration k. SI units, rad; frames W (world), O (object).
# Per-finger arrays hold [f1, f2]; (2, 2) quantities are flattened row-major.
std_msgs/Header header
uint32 segment            # protocol segment
uint32 iteration          # k
bool use_curvatures       # the protocol segment's mode
uint8 stage               # 0 virtual circumference, 1 local curvatures
float64 force_n           # F_k, mean of both pads
float64[] finger_force_n  # (2,)
float64 gamma_rad         # estimated gamma_k
float64 gamma_paper_rad   # Eq. (2) value
float64 gamma_target_rad  # gamma_d
float64 gamma_next_rad    # gamma_k+1
float64 eps_o_rad
float64 d_m
float64 d_next_m
float64 theta_rad         # direction of P1_k -> P2_k in W
float64[] s_m             # (2,) pad coordinate of each contact
float64[] p_contact_w     # (2, 2) P_i,k
float64[] normal_w        # (2, 2) inward pad normals
float64[] p_star_w        # (2, 2) P_i*
float64[] p_target_w      # (2, 2) P_i,k+1
float64[] q_target_rad    # (4,) Q_k+1
bool reachable
float64[] p_mapped_o      # (2, 2) P_i,k^o
bool mapping_flagged
bool[] fit_ok
bool[] fit_used
string[] fit_reason
float64[] fit_radius_m    # inf = flat
float64[] fit_curvature_per_m
float64[] fit_center_o_m  # (2, 2), nan when there is none
float64[] fit_center_w_m  # (2, 2), nan when there is none
float64[] fit_rms_m
float64[] fit_curvature_std_per_m
float64[] fit_arc_span_rad
uint32[] fit_n_points
float64[] fit_curvature_low_per_m   # 95 % interval of the curvature, nan when there is none
float64[] fit_curvature_high_per_m
bool[] fit_oracle         # the curvature was given (the simulation's truth, an ablation), not estimated
string termination        # empty while running
string note               # events of this iteration, ';'-separated
""",
        HEADER,
        TIME,
    ]),
    TYPE_CONTACTS: SEP.join([
        "# Simulation ground truth; never read by the controller.\n"
        "std_msgs/Header header\n"
        "float64[] contact_w_m       # (2, 2) true contact points in W, nan if none\n"
        "float64[] contact_radius_m  # (2,) true local radius of curvature, inf = flat\n"
        "float64[] contact_force_n   # (2,) true normal force on each pad\n",
        HEADER,
        TIME,
    ]),
    TYPE_TIMING: SEP.join([
        "# Wall-clock cost of one iteration, s (the only non-deterministic topic).\n"
        "std_msgs/Header header\nuint32 iteration\nfloat64 controller_s\n"
        "float64 physics_s\nfloat64 sensor_s\nfloat64 logging_s\n",
        HEADER,
        TIME,
    ]),
}

# StepRecord / FingerFit attributes and their ManipulationStep fields (same names; the
# FingerFit ones as per-finger arrays ``fit_<name>``; arrays flattened row-major).
STEP_SCALARS = ("segment", "iteration", "use_curvatures", "stage", "force_n", "gamma_rad",
                 "gamma_paper_rad", "gamma_target_rad", "gamma_next_rad", "eps_o_rad", "d_m",
                 "d_next_m", "theta_rad", "reachable", "mapping_flagged", "termination", "note")
STEP_ARRAYS = {"finger_force_n": (2,), "s_m": (2,), "p_contact_w": (2, 2), "normal_w": (2, 2),
                "p_star_w": (2, 2), "p_target_w": (2, 2), "q_target_rad": (4,),
                "p_mapped_o": (2, 2)}
FIT_SCALARS = ("ok", "used", "reason", "radius_m", "curvature_per_m", "rms_m",
                "curvature_std_per_m", "arc_span_rad", "n_points", "curvature_low_per_m", "curvature_high_per_m",
                "oracle")
FIT_ARRAYS = ("center_o_m", "center_w_m")

TOPIC_TYPES = {
    TOPIC_JOINTS: TYPE_JOINT_STATE,
    TOPIC_TACTILE: TYPE_TACTILE,
    TOPIC_STEP: TYPE_STEP,
    TOPIC_POSE: TYPE_POSE2D,
    TOPIC_CONTACTS: TYPE_CONTACTS,
    TOPIC_TIMING: TYPE_TIMING,
}
MCAP_MAGIC = b"\x89MCAP0\r\n"
NS = 1_000_000_000
