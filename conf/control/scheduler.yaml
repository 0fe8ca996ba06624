# Adaptive scheduling (vinet_lightning.control.scheduler.SchedulerSettings).
window: 5              # last valid predictions kept as votes
min_votes: 4           # votes a class needs to become active (window 1 / votes 1: no debouncing)
min_dwell_s: 0.5       # minimum time between two switches
timeout_s: 1.0         # no valid prediction for this long -> fallback
fallback: null         # before the first decision, after a timeout; null: the first controller (p0 of the catalog)
