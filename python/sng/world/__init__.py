"""The traffic world: SUMO-backed maps, routes, expert driving, cameras, datasets.

See python/sng/world/README.md. Submodules: maps, network, routing, sim, expert, camera, render,
scene, shards, dataset, generate, closed_loop, preview, cli.
"""
