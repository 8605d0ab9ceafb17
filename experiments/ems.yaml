# EMS: the RL switcher picks the system at each boundary from the robot state.
# The RL switcher lands with the Stage III issue; until then this file runs the fixed
# every-4 schedule so the process set is the same one EMS will use.
experiment: ems
system: EMS (placeholder schedule every-4 until the RL switcher lands)
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: expert, executable: 5, redundant: 1}
fast_policy: {kind: expert, executable: 1, redundant: 0}
switcher: {kind: every-k, every_k: 4}
