# The two-drive scene of Table 1 and Figs. 9-10 (ours: the paper gives no numbers for it).
# A thin obstacle (a blade on the column l1 = 43) blocks the straight route from C0 to CK.
# Passing above it keeps both drives inside the "cone" |dl2| <= |dl1|, so the Chebyshev
# length equals the l1 travel (47); passing below forces a leg where l2 dominates (51).
# The two taut routes have (almost exactly) the same Euclidean length, as in the paper.
name: table1
mechanism: {kind: joint_space, m: 2, lmin: 0.0, lmax: 100.0}
forbidden:
  shapes: [{rect: [42.6, 43.4, 28.6, 52.4]}]
grid: {L: 100}
start: {lengths: [10.0, 30.0]}
goal: {lengths: [57.0, 46.0]}
alpha: 0.001
vmax: 1.0
