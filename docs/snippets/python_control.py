from derive.analysis.plant import config
from derive.analysis.loops import interop
sc = config.load()                       # or config.load("my_spacecraft.toml")
tf = interop.plant_tf(sc)                # (21), (23), (24): control.TransferFunction
pt = interop.pointing_tf(sc, k=1.0)      # (35), (36)
cl = interop.closed_loop_ss(sc, k=1.0, knut=2e4, tau1=36.0, tau2=37.0)   # control.StateSpace
print(cl.poles())
