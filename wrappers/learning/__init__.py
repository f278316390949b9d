"""The learned model, fenced: the CVAE, its training and checkpoints, and its safetensors model files (torch).

* :mod:`wrappers.learning.cvae` — the conditional VAE (paper Sec. 4);
* :mod:`wrappers.learning.layers`, :mod:`wrappers.learning.loss` — its parts and objective;
* :mod:`wrappers.learning.dependent` — dependent sample sets;
* :mod:`wrappers.learning.training`, :mod:`wrappers.learning.checkpoints` — resumable training;
* :mod:`wrappers.learning.model_io` — ``model.safetensors`` + ``config.json``, never pickled.

Nothing outside this subpackage imports torch at module level.
"""
