"""Parts shared by every learner: config, env factory, replay buffer, networks, checkpoints, loop."""
