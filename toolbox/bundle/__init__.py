"""Reading a model bundle as data: the manifest's fields type-checked (``manifest``), the
``.skops`` file read once without following links and its zip checked (``read``), every node of
skops' schema checked against an exact allow-list (``types``, ``schema``) before skops builds
it, and the trees of the built estimator checked (``trees``); the refit data of a portable
bundle (``refit.npz``) read the same way and its arrays checked for dtype and shape
(``arrays``). :mod:`toolbox.model` loads
bundles through it; every refusal is one :class:`toolbox.bundle.read.BundleError`.

It imports nothing of the toolbox outside this package."""
