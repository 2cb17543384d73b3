"""A parallel-plate flow chamber: the pump's flow rate and the channel give the wall shear rate.

E. coli (r = 0.75 um) on a 2 um type 1 pilus with the FimH catch bond, in a 100 um x 2 mm channel, at three pump
rates. S = 6 Q/(w h^2) with the finite-width correction (tetherflow.channel); the channel must hold the cell well
inside its near-wall linear shear, and its Reynolds number is reported.
"""

import tetherflow as tf
from tetherflow.bonds import bond_preset

channel = tf.ParallelPlate(height="100 um", width="2 mm")
bond = bond_preset("fimh_mannose")
print(f"{'Q (uL/min)':>10} {'S (1/s)':>9} {'channel Re':>10} {'peak (pN)':>9} {'survival':>9}")
for q in ("1 uL/min", "10 uL/min", "50 uL/min"):
    flow = tf.Flow.from_flow_rate(q, channel)
    sc = tf.presets.scenario(radius="0.75 um", tether=tf.HelixPilus(length="2 um"), flow=flow)
    traj = tf.simulate(sc, bond)
    _, peak = traj.peak()
    print(f"{q.split()[0]:>10} {flow.shear_rate_1_s:9.4g} {sc.channel_reynolds:10.3g} {peak * 1e12:9.4g} "
          f"{traj.survival[-1]:9.4f}")
