"""The recipes: one file per method, each a bill of materials (config, env, modules, loss,
collector, buffer, optimizer, one loop) that registers its method. Run one with
``python -m recipes.meta_sac`` (or ``python recipes/meta_sac.py`` from an installed checkout)."""
