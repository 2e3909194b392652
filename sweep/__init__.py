"""The sweep stage: robustness sweeps of a model's closed loop, many runs as Dask tasks, results in Parquet.

``underact sweep MODEL…`` reads each sweep the model declares (:class:`underact.derive.spec.Sweep`, in model.json),
draws its runs (:mod:`sweep.sample`), designs the controller at each distinct sample time (:mod:`sweep.designs`),
runs chunks of them on a ``dask.distributed`` cluster (:mod:`underact.sweep.cluster`) through the controller kind's
runner (:mod:`sweep.runners`; the state-feedback kinds through the one adapter :mod:`sweep.backend`), and writes
``build/<model>/sweep/<sweep>.parquet``, a summary (``.md``, ``.json``) and figures (:mod:`underact.sweep.report`,
:mod:`underact.sweep.plots`). Nothing here names a model: model-specific metrics and figures are the model's
``sweep_metrics`` and ``sweep_figures`` plug-ins (:data:`underact.derive.registry.HOOKS`).
"""
