# System 2 remote, System 1 local: experiments/fixed_switching.yaml with the slow
# policy served over openpi's websocket protocol (docs/remote_policies.md). Start the
# server first, then the rig:
#   ./ems serve models/s2 --port 8000 &
#   ./ems launch experiments/remote/s2_remote.yaml
# Lockstep, the same seeds: the same actions as fixed_switching.yaml in-process (the
# views travel as rendered, the state in float64, the episode keys with it), checked by
# tests/rig/remote_policy_test.cc. A real openpi server: experiments/remote/openpi_libero.yaml.
experiment: s2_remote
system: fixed-every-4-remote-s2
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy:
  kind: websocket
  executable: 5
  redundant: 1
  websocket:
    url: ws://127.0.0.1:8000
    image_size: 0        # the 128 px views as rendered; ems serve's model resizes them itself
    resize: none
    rig_extras: true     # episode id, tick and task travel too: the server starts episodes exactly
    request_timeout_s: 10.0
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: every-k, every_k: 4}
