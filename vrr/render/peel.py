"""Depth peeling: Mitsuba integrator plugin ``vrr_peel``.

``vrr_peel`` wraps another integrator (its child, default ``path``). Before shading, each
camera ray skips the first ``skip`` *objects* it meets (an object is one Mitsuba shape: a
ray that enters a cube leaves through the same cube's back face and skips that too), then
the child integrator shades the ray from just past the last skipped surface. Layer ``k`` of a
layered render is ``skip = k``.

Approximation: the skipped objects are removed for the camera ray only. They still cast
shadows and still reflect light onto what lies behind them, so the revealed surface is lit as
in the full scene (a surface in the skipped object's shadow stays dark).
"""

from __future__ import annotations

__all__ = ["make_peel_integrator_class", "MAX_CROSSINGS"]

#: Surfaces of one object a peeled ray may cross before giving up (a closed convex shape
#: has 2; letter meshes up to ~6). Unrolled in the kernel, so kept small.
MAX_CROSSINGS = 8


def make_peel_integrator_class():
    """The ``vrr_peel`` integrator class for the current Mitsuba variant."""
    import drjit as dr
    import mitsuba as mi

    def peel_ray(scene, ray, skip: int, active):
        """Ray moved past the first ``skip`` objects, and whether it still hits anything."""
        ray = mi.Ray3f(ray)
        for _ in range(skip):
            si = scene.ray_intersect(ray, active)
            first = si.shape
            valid = active & si.is_valid()
            ray = mi.Ray3f(dr.select(valid, si.spawn_ray(ray.d), ray))
            for _ in range(MAX_CROSSINGS - 1):
                nxt = scene.ray_intersect(ray, valid)
                same = valid & nxt.is_valid() & (nxt.shape == first)
                ray = mi.Ray3f(dr.select(same, nxt.spawn_ray(ray.d), ray))
                valid = same
                if not dr.is_jit_v(mi.Float) and not bool(same):
                    break
        return ray

    class VrrPeelIntegrator(mi.SamplingIntegrator):
        def __init__(self, props):
            mi.SamplingIntegrator.__init__(self, props)
            self.skip = int(props["skip"]) if "skip" in props else 1
            if self.skip < 0:
                raise ValueError(f"vrr_peel: skip must be >= 0, got {self.skip}")
            if "inner" in props:
                self.inner = props["inner"]
            else:
                self.inner = mi.load_dict({"type": "path"})

        peel = staticmethod(peel_ray)

        def sample(self, scene, sampler, ray, medium=None, active=True):
            peeled = VrrPeelIntegrator.peel(scene, ray, self.skip, active)
            new_ray = mi.RayDifferential3f(peeled)
            return self.inner.sample(scene, sampler, new_ray, medium, active)

        def aov_names(self):
            return self.inner.aov_names()

        def to_string(self):
            return f"VrrPeelIntegrator[skip={self.skip}, inner={self.inner}]"

    return VrrPeelIntegrator
