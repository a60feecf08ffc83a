"""Records the plant's readings as they were at commit f3dce4a (before the plant profiles):
the `ideal` profile must reproduce them at the first plant's 2 ms physics step (tests/golden/test_samples.py
sets it explicitly). Usage, at that commit: python make_ideal_reference.py OUT.npz"""
import numpy as np, sys
from tactile_cli.run.config import RunConfig, parse_protocol
from tactile_cli.model.objects import make_object
from tactile_cli.run.runner import NullSink, run

class Keep(NullSink):
    def __init__(self): self.m = []; self.f = []
    def write_measurement(self, m): self.m.append(m)
    def write_step(self, s): self.f.append(s.force_n)

out = {}
for name, obj, proto, seed in (("circle", "circle", "+2c,0", 3), ("ellipse", "ellipse", "+5c,-5c,+5,0", 0)):
    k = Keep()
    s = run(RunConfig(make_object(obj), protocol=parse_protocol(proto), seed=seed), k)
    out[f"{name}_stamp_ns"] = np.array([m.stamp_ns for m in k.m], dtype=np.int64)
    out[f"{name}_joints_rad"] = np.array([m.joints_rad for m in k.m])
    out[f"{name}_texels"] = np.array([[m.texels1, m.texels2] for m in k.m], dtype=np.int16)
    out[f"{name}_force_n"] = np.array(k.f)
    print(name, s.iterations, [x.iterations for x in s.segments])
np.savez_compressed(sys.argv[1], **out)
