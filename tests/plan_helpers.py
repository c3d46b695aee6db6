"""Shared plan files for the tests of vmapped seeds (no tests here).

``VMAPPED_PLAN``: one tiny run of 2 seeds whose ``gpu`` scale asks for them in one vmapped process
(``vmap_seeds = true``), small enough to train, collect and analyse in seconds.
"""

VMAPPED_PLAN = """[plan]
name = "vm"

[scales.gpu]
vmap_seeds = true
seeds = [1, 2]
epochs = 2
checkpoint_every = 1
epoch_length = 100
warmup_steps = 50
batch_size = 16
eval_episodes = 0
algo_config = { hidden = [8, 8] }
collect = { n_episodes = 3, n_steps = 60 }

[scales.gpu.analysis]
window = "fixed"
start = 0
length = 40
desired_dist = false
x_speed_index = false
n_episodes = 3
n_components = 3

[[runs]]
name = "A"
env_id = "VA-Energy0-v0"
"""
