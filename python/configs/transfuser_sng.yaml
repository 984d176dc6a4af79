# Plug-and-play: the same Transfuser-like planner with SNG (path + TBT) instead of the command.
model:
  preset: tiny
  name: transfuser_sng
  arch: transfuser
  navigation: path_tbt
data:
  kind: sng
  root: data/sng-default
  num_workers: 1
  path_noise: true
train:
  epochs: 4            # sized to ~30 min on the shared 2-core machine
  batch_size: 32
  lr: 5.0e-4
  seed: 0
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/transfuser_sng
