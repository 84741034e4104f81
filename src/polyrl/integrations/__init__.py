"""Adapters to other libraries: Stable-Baselines3's learners (declared for the settings'
catalogue in ``sb3_learners``, trained in ``sb3_baselines``), its action noise, and loading
and evaluating trained policies, whichever library trained them."""

# The file an SB3 run saves its trained model to, in its run directory.
SB3_MODEL = "model.zip"
