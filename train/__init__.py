"""SB3 training of PMA agents: hyperparameters, wrappers, the residual agent, saved-agent loading."""
