"""Registration of vrr's Mitsuba plugins (``vrr_eye`` sensor, ``vrr_peel`` integrator).

Mitsuba keeps one plugin registry per variant, and a Python plugin class derives from that
variant's ``mi.Sensor``/``mi.SamplingIntegrator``; :func:`register` builds and registers the
classes for the current variant once.
"""

from __future__ import annotations

__all__ = ["register", "plugin_class"]

_REGISTERED: dict[str, dict[str, type]] = {}


def register() -> None:
    """Register ``vrr_eye`` and ``vrr_peel`` for the current Mitsuba variant (idempotent)."""
    import mitsuba as mi

    variant = mi.variant()
    if variant in _REGISTERED:
        return
    from vrr.render.eye_sensor import make_eye_sensor_class
    from vrr.render.peel import make_peel_integrator_class

    eye_sensor = make_eye_sensor_class()
    peel = make_peel_integrator_class()
    mi.register_sensor("vrr_eye", lambda props: eye_sensor(props))
    mi.register_integrator("vrr_peel", lambda props: peel(props))
    _REGISTERED[variant] = {"vrr_eye": eye_sensor, "vrr_peel": peel}


def plugin_class(name: str) -> type:
    """The registered class of plugin ``name`` for the current variant."""
    import mitsuba as mi

    register()
    return _REGISTERED[mi.variant()][name]
