"""Fitting bond (and tether) parameters to experimental data, with honest uncertainties (physics.md §10).

>>> from tetherflow import inference
>>> res = inference.fit("lifetimes.csv", model="catch_slip", kind="lifetimes", compare=["bell"])  # doctest: +SKIP
>>> res.to_json()["parameters"]                                                               # doctest: +SKIP
>>> res.write_toml("fit.toml"); res.plot("fit.png")                                            # doctest: +SKIP
>>> bond, provenance = inference.load_fit_bond("fit.toml")                                     # doctest: +SKIP

Data kinds (:mod:`.data`): lifetimes at constant force (right-censored), rupture forces under constant loading
rates, detachment assays (attached/total against shear rate, with a scenario whose simulated tension loads the
bond). Models (:mod:`.models`): Bell, two-pathway catch-slip, Dembo, N-state Markov (presets or a scenario's
structure). Exact likelihoods (:mod:`.likelihood`), maximum likelihood with profile and Hessian intervals
(:mod:`.estimate`), AIC/BIC and a bootstrap likelihood-ratio test (:mod:`.compare`), predictions with bands
(:mod:`.predict`), emcee sampling (:mod:`.bayes`), fit files (:mod:`.fitfile`), plots (:mod:`.plots`), and a
fit carried into flow: a fit file rebuilt (:func:`~.runband.load_fit`) and the band of a run's survival
(:mod:`.runband`).

Summary data (what papers print: mean lifetimes, off-rates, survival curves against force, mean rupture
forces against loading rate) have their own kinds, readers and likelihoods (:mod:`.summary`,
:mod:`.summary_likelihood`; docs/inference.md).
"""

import importlib

#: Public name -> submodule. The submodules are imported on first use (PEP 562), so that ``import tetherflow``
#: and the command line do not pay for scipy.stats and the likelihood kernels until a fit is asked for.
_LAZY = {
    "fit": "api", "prepare": "api",
    "DATA_KINDS": "data", "DetachmentData": "data", "LifetimeData": "data", "RampData": "data",
    "read_data": "data", "write_csv": "data",
    "LifetimeMeansData": "summary", "OffRateData": "summary", "RampMeansData": "summary",
    "SurvivalCurveData": "summary", "sample_lifetime_means": "synthetic", "sample_off_rates": "synthetic",
    "sample_ramp_means": "synthetic", "sample_survival_curve": "synthetic",
    "load_fit_bond": "fitfile", "write_fit_toml": "fitfile",
    "FitResult": "fitresult",
    "MODEL_NAMES": "models", "make_model": "models",
    "Prediction": "predict",
    "load_fit": "runband", "survival_band": "runband", "with_band": "runband",
    "sample_detachment": "synthetic", "sample_lifetimes": "synthetic", "sample_ramp": "synthetic",
}


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["DATA_KINDS", "MODEL_NAMES", "DetachmentData", "FitResult", "LifetimeData", "LifetimeMeansData",
           "OffRateData", "Prediction", "RampData", "RampMeansData", "SurvivalCurveData", "fit", "load_fit",
           "load_fit_bond", "make_model", "prepare", "read_data", "sample_detachment", "sample_lifetime_means",
           "sample_lifetimes", "sample_off_rates", "sample_ramp", "sample_ramp_means", "sample_survival_curve",
           "survival_band", "with_band", "write_csv", "write_fit_toml"]
