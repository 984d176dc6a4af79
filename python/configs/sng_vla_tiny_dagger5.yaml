# DAgger, every round aggregated: dagger4 (configs/sng_vla_tiny_dagger4.yaml) fine-tuned 1 epoch
# on the on-policy data of rounds 2, 3 and 4 with 20,000 expert samples, the same recipe (pose
# weights 1 / t, targets held before a red line). dagger4, trained on rounds 3 and 4 only, ran
# red lights again (4-6 per suite run; dagger3, with round 2's creeping states, none): the
# states of an earlier policy stay in the data, as DAgger aggregates them (Ross et al. 2011).
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger5.yaml
model:
  preset: tiny
  name: sng_vla_tiny_dagger5
  arch: sng_vla
  navigation: path_tbt
  cameras: [front, front_narrow]
  lights: true
data:
  kind: sng
  root: data/junctions       # the base run's data (the token table must be the same)
  extra_roots: [data/onpolicy2, data/onpolicy3, data/onpolicy4]
  extra_repeat: 1
  max_train_samples: 20000   # of data/junctions' train split, spread evenly (+ all on-policy)
  num_workers: 1
  path_noise: true
  nav_dropout: 0.2
  hold_at_red: true
  val_filter: junction
train:
  init_from: runs/sng_vla_tiny_dagger4/last.pt
  epochs: 1
  batch_size: 32
  lr: 1.0e-4
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 0
  schedule: cosine
  stop_metric: l2_mean
  patience: 0
  checkpoint_every: 200
  pose_weights: [8, 4, 2.67, 2, 1.6, 1.33, 1.14, 1]
  threads: 1
  out_dir: runs/sng_vla_tiny_dagger5
