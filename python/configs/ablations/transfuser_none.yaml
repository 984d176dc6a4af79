# Command ablation: the command baseline trained without navigation (the command ablation's 'removed').
# configs/transfuser_command.yaml with model.navigation none (held to it by tests/test_reproduce.py).
model:
  preset: tiny
  name: transfuser_none
  arch: transfuser
  navigation: none
  cameras: [front, front_narrow]   # the 30 deg camera sees lights and cars at stopping distance
data:
  kind: sng
  root: data/junctions       # sng-world generate --recipe junctions --out data/junctions --scenes 450 --seed 0
  num_workers: 1
  path_noise: true
  val_filter: junction
train:
  epochs: 6            # cap (~270k samples); cosine to 0 at the cap, early stop at a plateau
  batch_size: 32
  lr: 1.0e-3
  seed: 0
  schedule: cosine
  stop_metric: l2_mean
  patience: 3          # stop after 3 epochs without a better val l2_mean (> 0.005 m); best.pt kept
  min_delta: 0.005
  checkpoint_every: 200  # [steps] last.pt also mid-epoch; resume with --resume auto
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/transfuser_none
