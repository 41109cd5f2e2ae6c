"""System identification: fit the plant's parameters to a recording of a rig.

``data`` loads and checks recordings, ``excitation`` makes excitation signals and simulates a
stand-in rig (``separation``: can a recording tell two parameter sets apart at all),
``simulate`` runs many parameter sets at once, ``fit`` is the multiple-shooting least-squares
fit (its phases; ``problem``: the residuals and batched Jacobian of one recording) with its
intervals and identifiability check (``intervals``).
"""

from pma_gym.sysid.data import Recording, check_recording, load_recording
from pma_gym.sysid.excitation import excitation, record, separation
from pma_gym.sysid.fit import FITTABLE, FitResult, fit

__all__ = ["FITTABLE", "FitResult", "Recording", "check_recording", "excitation", "fit", "load_recording",
           "record", "separation"]
