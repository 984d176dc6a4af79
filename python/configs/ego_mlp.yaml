# Baseline: ego-status MLP (AD-MLP-like) with the driving command; no camera, no SNG.
model:
  preset: tiny
  name: ego_mlp
  arch: ego_mlp
  navigation: command
data:
  kind: sng
  root: data/junctions       # sng-world generate --recipe junctions --out data/junctions --scenes 450 --seed 0
  num_workers: 1
train:
  epochs: 60           # cap; training normally stops earlier at the validation plateau
  batch_size: 64
  lr: 1.0e-3
  seed: 0
  schedule: plateau    # warm-up, then constant; x0.5 after 2 epochs without a better val l2_mean
  lr_patience: 2
  lr_factor: 0.5
  stop_metric: l2_mean
  patience: 6          # stop after 6 epochs without a better val l2_mean (> 0.005 m); best.pt kept
  min_delta: 0.005
  checkpoint_every: 200  # [steps] last.pt also mid-epoch; resume with --resume auto
  threads: 1
  out_dir: runs/ego_mlp
