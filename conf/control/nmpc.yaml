# NMPC of eq. (4) per known terrain: `default` plus per-terrain overrides (the paper tunes the
# NMPC by hand on each known terrain). Fields: vinet_lightning.control.nmpc.NMPCSettings.
# Weights and bounds are runtime parameters of one compiled solver, so terrains may differ in
# them freely; horizon, ts, solver, qpsol and max_iter define the compiled problem.
default:
  horizon: 20            # N
  ts: 0.05               # T_s (s) = the simulator's control period (20 Hz)
  q: [20.0, 20.0, 1.0]   # diag Q on [x, y, theta] error
  r: [0.5, 0.1]          # diag R on u - u_ref
  rd: [2.0, 0.5]         # diag R_d on delta u
  u_min: [-0.5, -1.5]    # [v m/s, omega rad/s]
  u_max: [0.5, 1.5]
  du_max: [1.0, 4.0]     # |delta u| per second
  solver: sqpmethod      # or ipopt
  qpsol: qpoases        # or qrqp (slow when many bounds are active: 0.2 s per solve)
  max_iter: 20
  time_budget_s: 0.025   # a solve slower than this is a fault (half the control period)
  max_shift_steps: 5     # faults bridged by the shifted previous plan before a safe stop
terrains:
  black_carpet: {}
  concrete: {}
  grass:                 # soft, slippy: smoother commands
    rd: [3.0, 1.0]
  soil:
    rd: [3.0, 0.8]
  mulch:                 # loose: smoother commands, heavier heading weight
    q: [20.0, 20.0, 2.0]
    rd: [3.0, 1.0]
