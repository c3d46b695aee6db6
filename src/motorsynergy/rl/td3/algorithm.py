"""Registration of TD3 in the algorithm registry."""

from motorsynergy.rl.registry import Algorithm, register
from motorsynergy.rl.td3.config import TD3Config
from motorsynergy.rl.td3.update import init_state, make_explore, make_policy_apply, make_update

TD3 = register(Algorithm(name="td3", config_type=TD3Config, init_state=init_state, make_update=make_update,
                         make_explore=make_explore, make_policy_apply=make_policy_apply,
                         sparse_metrics=("actor_loss",)))
