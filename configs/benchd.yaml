# benchd on a lab PC (configs/benchd.service runs it). Every key is described in docs/daemon.md.
# Relative paths are relative to this file.
bench: bench.sim.yaml              # the lab's bench config; this one simulates the bench in-process
data_dir: /var/lib/bench           # bench.sqlite, recordings/, reports/cID/, benchd.log
socket: /run/bench/benchd.sock     # the control API (mode 0660: the service's group may use it)
log:
  max_size_mb: 10                  # benchd.log is rotated at this size
  files: 5
suspend:                           # riding through device faults
  clear_s: 60                      # a fault must stay clear this long before the trial is repeated
  probe_s: 5                       # how often a suspended bench probes its devices
  max_retries: 3                   # a trial interrupted a fourth time ends the campaign in error
  max_suspended_h: 4               # one suspension longer than this ends it in error
# notify: /usr/local/bin/bench-notify   # run at every campaign's end: BENCH_CAMPAIGN_ID, ...
max_connections: 256               # control API connections at once; one more is refused
reserved_connections: 16           # the last of them for the Unix socket only (not TCP)
max_connections_per_peer: 200      # for one user on the socket, one address over TCP
idle_timeout_s: 60                 # a connection with no request this long is closed
line_timeout_s: 10                 # a request line must end this soon after it starts
# tcp:                             # off by default; always needs a token (loopback too)
#   address: 127.0.0.1
#   port: 7878
#   token: a-long-random-string    # 16 characters at least, no blanks (openssl rand -hex 16)
