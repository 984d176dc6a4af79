# The DAgger recipe as one fine-tune of a base run, for training seeds: a sng_vla_tiny base run
# (configs/sng_vla_tiny.yaml, any train.seed) gets the light input and is fine-tuned 2 epochs on
# the on-policy data of DAgger rounds 2, 3 and 4 (collected by the chain of seed 1: dagger1, dagger2w,
# dagger3; configs/sng_vla_tiny_dagger*.yaml) with 20,000 expert samples, pose weights 1 / t and
# targets held before a red line. dagger5 reaches the same data through five fine-tunes in a row;
# this recipe reaches it in one, so that the seeds' spread is measured on one recipe.
# The base runs of seeds 1 and 2 (configs/sng_vla_tiny.yaml train.seed=k train.epochs=4
# train.out_dir=runs/sng_vla_tiny_seedk); dagger5's chain starts from seed 1's:
#   cd python && ../.venv/bin/python train.py --config configs/sng_vla_tiny_dagger_agg.yaml \
#     train.seed=k train.init_from=runs/sng_vla_tiny_seedk/last.pt \
#     train.out_dir=runs/sng_vla_tiny_dagger_agg_seedk
model:
  preset: tiny
  name: sng_vla_tiny_dagger_agg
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
  init_from: runs/sng_vla_tiny_seed1/last.pt   # a base run (weights only; the light encoder is new)
  epochs: 2
  batch_size: 32
  lr: 3.0e-4
  weight_decay: 0.01
  warmup_ratio: 0.03
  seed: 1
  schedule: cosine
  stop_metric: l2_mean
  patience: 0
  checkpoint_every: 200
  pose_weights: [8, 4, 2.67, 2, 1.6, 1.33, 1.14, 1]
  threads: 1
  out_dir: runs/sng_vla_tiny_dagger_agg   # seed k: the header's train.out_dir
