# SNG ablation ID 3 (the SNG-VLA paper's ablation table): navigation path 2 x 20 m only.
# configs/sng_vla_tiny.yaml with only the navigation input changed (held to it by
# tests/test_reproduce.py); python reproduce.py --table sng trains it per seed.
model:
  preset: tiny
  name: sng_3_path2x20
  arch: sng_vla
  navigation: path
  num_path_points: 2
  path_spacing_m: 20.0
  cameras: [front, front_narrow]   # the 30 deg camera sees lights and cars at stopping distance
data:
  kind: sng
  root: data/junctions       # sng-world generate --recipe junctions --out data/junctions --scenes 450 --seed 0
  num_workers: 1
  path_noise: true
  nav_dropout: 0.0     # navigation dropout applies to path_tbt only
  val_filter: junction
train:
  epochs: 6            # cap (~270k samples); cosine to 0 at the cap, early stop at a plateau
  batch_size: 32
  lr: 1.0e-3
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  schedule: cosine
  stop_metric: l2_mean
  patience: 3          # stop after 3 epochs without a better val l2_mean (> 0.005 m); best.pt kept
  min_delta: 0.005
  checkpoint_every: 200  # [steps] last.pt also mid-epoch; resume with --resume auto
  threads: 1          # one thread per process: on a shared 2-core machine 2 threads oversubscribe
  out_dir: runs/sng_3_path2x20
