# benchd against `bench devsim` in another process, sped up 100 times (docs/daemon.md):
#   bench devsim --bench configs/bench.devsim.yaml --imu-port 29536 --time-scale 100 &
#   benchd --config configs/benchd.devsim.yaml
#   bench submit --socket out/benchd/benchd.sock configs/campaigns/paper-table1.yaml
bench: bench.devsim.yaml
data_dir: ../out/benchd
time_scale: 100                    # the same as bench devsim's --time-scale
suspend:
  clear_s: 60
  probe_s: 5
