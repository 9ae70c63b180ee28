"""The ray-traced eye: Mitsuba sensor plugin ``vrr_eye``.

A thin-lens camera whose lens is a person's eye. For a pupil point ``u`` (metres, OSA axes =
the sensor's camera frame) and a pixel direction ``φ`` (tangent-plane coordinates, as a
pinhole through that pixel), the traced ray leaves ``u`` with slopes

    ``d = φ − u / f − ∇W(u)``

(``f`` the focus distance; ``∇W`` the residual wavefront's slopes in radians). Reversed, light
from a point source at angle ``θ`` reaches the pixel ``φ = θ + ∇W(u)``: it lands at
``s = +∇W_tot(u)``, the sign chain of :mod:`vrr.pointspread`. OSA +x is the camera's +x, which
Mitsuba shows on the image's left, so the render is the patient's view.

With no aberrations this is Mitsuba's ``thinlens`` (aperture radius = pupil radius,
``focus_distance`` = f), sample for sample: the pupil is sampled with the same concentric map.

Properties
----------
``focus_distance_m`` (float, required; ``inf`` allowed), ``pupil_diameter_mm`` (float;
default the eye's viewing pupil, or 3 mm with no eye), ``eye`` (string: preset name or eye
file, loaded with :func:`vrr.load_eye`), ``chromatic`` (string ``luminance``, ``retinal`` or
``none``, or a boolean: true = retinal), ``stiles_crawford_rho`` (float, mm⁻²; default the
eye's), ``to_world``, ``fov`` (degrees), ``fov_axis`` (``x``, ``y``, ``diagonal``,
``smaller``, ``larger``), ``near_clip``, ``far_clip``, ``scatter`` (boolean; below), plus
``film`` and ``sampler`` children.

The residual wavefront for an eye focused at ``f`` is
``eye.wavefront_at(eye.defocus_dpt(f, f))``: the thin-lens term ``u / f`` carries the
``1/d − 1/f`` dependence on object distance.

Chromatic aberration (property ``chromatic``, default the eye's own mode; ``none`` without an
eye) follows the PSF engine's modes (:mod:`vrr.optics.eye`). In every mode but ``none`` the
eye's chromatic vergence shift ``ΔRx(λ)`` (:meth:`Eye.chromatic_defocus_dpt`) changes
``c(2,0)`` by ``-ΔRx R²/(4√3)``, whose slope is ``-ΔRx u``: the traced slope gains
``+ΔRx(λ) u``.

``retinal``
    As ``psf_rgb``'s retinal mode: each ray carries one sRGB channel, chosen uniformly (weight
    3 on that channel, 0 on the others), and one of :data:`CHROMATIC_NODES` equal-weight
    wavelengths of that channel's clipped colour-matching function
    (:func:`vrr.pointspread.spectral.channel_wavelengths`). The channel and wavelength are
    drawn from the aperture sample's x (3 x 16 strata), which leaves 18 bits for the pupil
    position. Colour noise grows about √3-fold at equal spp.
``luminance``
    As ``psf_rgb``'s luminance mode: a ray's wavelength is one of :data:`CHROMATIC_NODES`
    equal-weight nodes of the photopic ``V(λ)``
    (:func:`vrr.pointspread.spectral.luminance_wavelengths`), drawn from the aperture sample's
    x (16 strata), and the ray carries all three channels (weight 1): a grey scene stays grey
    and the blur is the V(λ)-weighted one.

Cost: a gather per ray.

Intraocular scatter (property ``scatter``; default on for an eye that states an age or a
straylight value, :attr:`vrr.Eye.glare_spread`, as :func:`vrr.simulate` does; ``false`` turns
it off; ``true`` for an eye without one is an error): a ray is scattered with the GSF's
probability :attr:`~vrr.optics.scatter.GlareSpread.scattered_fraction` ``f``, drawn from the
aperture sample's y (``y < f``; the rest is remapped to the pupil's y). A scattered ray leaves
the pupil's centre along the pixel's chief direction turned by ``θ`` from
:meth:`~vrr.optics.scatter.GlareSpread.sample_deg` (tabulated at :data:`SCATTER_TABLE`
equal steps of ``u = y/f``) at an azimuth ``2π x``, weight 1: each pixel gathers
``(1 − f) ×`` the optical image plus ``∫ GSF(θ) L dΩ``, the same energy-conserving scatter
:mod:`vrr.layered.scatter` applies, so truths stay comparable with ``vrr.simulate``.

Stiles-Crawford apodisation is importance-sampled (weight 1 per ray), so it reshapes the blur
without darkening the image, as a PSF normalised to unit sum does.
"""

from __future__ import annotations

import math

import numpy as np

from vrr.checks import non_negative, positive
from vrr.optics.eye import chromatic_mode
from vrr.optics.pupil import stiles_crawford_radius2
from vrr.render.monomials import slope_monomials

__all__ = ["make_eye_sensor_class", "fov_x_deg"]

DEFAULT_PUPIL_MM = 3.0
#: Wavelengths per sRGB channel for chromatic aberration (equal-weight quadrature nodes).
CHROMATIC_NODES = 16
#: Entries of the scatter angle's inverse-CDF table (linear between them): 8193 steps of
#: ``u`` put the table's own interpolation error far below the 4096-angle CDF it reads.
SCATTER_TABLE = 8193


def fov_x_deg(fov_deg: float, axis: str, width: int, height: int) -> float:
    """Horizontal field of view from Mitsuba's ``fov``/``fov_axis`` convention, degrees."""
    aspect = width / height
    half = math.tan(math.radians(fov_deg) / 2.0)
    if axis == "x":
        return fov_deg
    if axis == "y":
        return math.degrees(2.0 * math.atan(half * aspect))
    if axis == "diagonal":
        return math.degrees(2.0 * math.atan(half * aspect / math.hypot(1.0, aspect)))
    if axis == "smaller":
        return fov_deg if aspect <= 1.0 else fov_x_deg(fov_deg, "y", width, height)
    if axis == "larger":
        return fov_deg if aspect >= 1.0 else fov_x_deg(fov_deg, "y", width, height)
    raise ValueError(
        f"fov_axis must be one of 'x', 'y', 'diagonal', 'smaller', 'larger', got {axis!r}"
    )


def _eye_from_props(props):
    from vrr.optics.eyefile import load_eye

    pupil = float(props["pupil_diameter_mm"]) if "pupil_diameter_mm" in props else None
    if "eye" in props:
        eye = load_eye(str(props["eye"]), pupil_diameter_mm=pupil)
        return eye, eye.pupil_diameter_mm, eye.stiles_crawford_rho
    pupil = DEFAULT_PUPIL_MM if pupil is None else positive(pupil, "vrr_eye: pupil_diameter_mm")
    return None, pupil, 0.0


def make_eye_sensor_class():
    """The ``vrr_eye`` sensor class for the current Mitsuba variant."""
    import drjit as dr
    import mitsuba as mi

    def horner(coefficients: np.ndarray, xi, eta):
        # Σ a[p, q] ξ^p η^q, nested Horner; coefficients are trace-time constants
        total = None
        for q in range(coefficients.shape[1] - 1, -1, -1):
            column = coefficients[:, q]
            nonzero = np.flatnonzero(column)
            inner = None
            for p in range(int(nonzero.max()) if nonzero.size else -1, -1, -1):
                c = float(column[p])
                inner = mi.Float(c) if inner is None else dr.fma(inner, xi, c)
            if inner is None:
                inner = mi.Float(0.0)
            total = inner if total is None else dr.fma(total, eta, inner)
        return total

    class VrrEyeSensor(mi.Sensor):
        def __init__(self, props):
            mi.Sensor.__init__(self, props)
            if "focus_distance_m" not in props:
                raise ValueError("vrr_eye: focus_distance_m is required (metres, or inf)")
            self.focus_distance_m = positive(
                float(props["focus_distance_m"]), "vrr_eye: focus_distance_m", allow_inf=True)
            eye, pupil_mm, rho = _eye_from_props(props)
            if "stiles_crawford_rho" in props:
                rho = non_negative(float(props["stiles_crawford_rho"]),
                                   "vrr_eye: stiles_crawford_rho")
            self.eye = eye
            self.pupil_diameter_mm = pupil_mm
            self.stiles_crawford_rho = rho
            if eye is not None:
                focus = self.focus_distance_m
                residual = eye.wavefront_at(eye.defocus_dpt(focus, focus))
                self.slope_x, self.slope_y = slope_monomials(residual)
            else:
                self.slope_x = self.slope_y = np.zeros((1, 1))
            self.aberrated = bool(np.any(self.slope_x) or np.any(self.slope_y))
            mode = eye.chromatic if eye is not None else "none"
            if "chromatic" in props:
                mode = chromatic_mode(props["chromatic"], "vrr_eye: chromatic")
            if mode != "none" and eye is None:
                raise ValueError(
                    f"vrr_eye: chromatic={mode!r} needs an eye (its reference wavelength)")
            self.chromatic = mode
            self._init_scatter(props)
            if mode != "none":
                from vrr.pointspread import spectral

                if mode == "retinal":
                    wavelengths, _ = spectral.channel_wavelengths(CHROMATIC_NODES)
                else:
                    wavelengths, _ = spectral.luminance_wavelengths(CHROMATIC_NODES)
                shifts = [eye.chromatic_defocus_dpt(float(lam)) for lam in wavelengths.ravel()]
                self.chromatic_dpt = mi.Float(np.array(shifts, dtype=np.float32))

            size = self.film().size()
            fov = float(props["fov"]) if "fov" in props else 45.0
            axis = str(props["fov_axis"]) if "fov_axis" in props else "x"
            self.fov_x = fov_x_deg(fov, axis, int(size[0]), int(size[1]))
            self.near_clip = float(props["near_clip"]) if "near_clip" in props else 1e-2
            self.far_clip = float(props["far_clip"]) if "far_clip" in props else 1e4
            camera_to_sample = mi.perspective_projection(
                self.film().size(), self.film().crop_size(), self.film().crop_offset(),
                self.fov_x, self.near_clip, self.far_clip,
            )
            self.sample_to_camera = mi.Transform4f(camera_to_sample.inverse())
            self.m_needs_sample_3 = True

        def _init_scatter(self, props):
            from vrr.layered.scatter import eye_glare

            wanted = bool(props["scatter"]) if "scatter" in props else None
            try:
                glare = eye_glare(self.eye, wanted) if self.eye is not None or wanted else None
            except ValueError as exc:
                raise ValueError(f"vrr_eye: {exc}") from None
            self.glare = glare
            self.scatter_fraction = 0.0 if glare is None else float(glare.scattered_fraction)
            if glare is not None:
                u = np.linspace(0.0, 1.0, SCATTER_TABLE)
                self.scatter_rad = mi.Float(np.radians(glare.sample_deg(u)).astype(np.float32))

        def _scatter_angle(self, v):
            # linear interpolation in the inverse-CDF table at v in [0, 1)
            t = v * (SCATTER_TABLE - 1)
            k = dr.minimum(mi.UInt32(t), SCATTER_TABLE - 2)
            w = t - mi.Float(k)
            low = dr.gather(mi.Float, self.scatter_rad, k)
            return dr.fma(w, dr.gather(mi.Float, self.scatter_rad, k + 1) - low, low)

        def sample_ray(self, time, wavelength_sample, position_sample, aperture_sample,
                       active=True):
            scattered = None
            if self.scatter_fraction > 0.0:
                f = self.scatter_fraction
                scattered = aperture_sample.y < f
                scatter_v = dr.clip(aperture_sample.y / f, 0.0, 1.0)
                aperture_sample = mi.Point2f(
                    aperture_sample.x,
                    dr.clip((aperture_sample.y - f) / (1.0 - f), 0.0, 1.0))
            radius_mm = 0.5 * self.pupil_diameter_mm
            weight = mi.Spectrum(1.0)
            if self.chromatic == "luminance":
                # peel a V(λ) wavelength node (16 strata) off the sample's x; all channels
                x16 = aperture_sample.x * CHROMATIC_NODES
                node = dr.minimum(mi.UInt32(x16), CHROMATIC_NODES - 1)
                aperture_sample = mi.Point2f(dr.clip(x16 - mi.Float(node), 0.0, 1.0),
                                             aperture_sample.y)
                shift_dpt = dr.gather(mi.Float, self.chromatic_dpt, node)
            elif self.chromatic == "retinal":
                # peel a channel (3 strata) and a wavelength node (16) off the sample's x
                x3 = aperture_sample.x * 3.0
                channel = dr.minimum(mi.UInt32(x3), 2)
                x16 = (x3 - mi.Float(channel)) * CHROMATIC_NODES
                node = dr.minimum(mi.UInt32(x16), CHROMATIC_NODES - 1)
                aperture_sample = mi.Point2f(dr.clip(x16 - mi.Float(node), 0.0, 1.0),
                                             aperture_sample.y)
                shift_dpt = dr.gather(mi.Float, self.chromatic_dpt,
                                      channel * CHROMATIC_NODES + node)
                weight = mi.Spectrum(dr.select(channel == 0, 3.0, 0.0),
                                     dr.select(channel == 1, 3.0, 0.0),
                                     dr.select(channel == 2, 3.0, 0.0))
            disk = mi.warp.square_to_uniform_disk_concentric(aperture_sample)
            if self.stiles_crawford_rho > 0.0:
                s_unit = dr.squared_norm(disk)
                s_mm2 = stiles_crawford_radius2(s_unit, self.stiles_crawford_rho, radius_mm,
                                                 log=dr.log)
                scale = dr.select(s_unit > 0.0, dr.safe_sqrt(s_mm2 / s_unit), 0.0)
                pupil_mm = disk * scale
            else:
                pupil_mm = disk * radius_mm
            u = pupil_mm * 1e-3  # metres
            near_p = mi.Point3f(self.sample_to_camera @ mi.Point3f(
                position_sample.x, position_sample.y, 0.0))
            inv_z = dr.rcp(near_p.z)
            slope_x = near_p.x * inv_z
            slope_y = near_p.y * inv_z
            if math.isfinite(self.focus_distance_m):
                slope_x -= u.x / self.focus_distance_m
                slope_y -= u.y / self.focus_distance_m
            if self.chromatic != "none":
                slope_x += shift_dpt * u.x
                slope_y += shift_dpt * u.y
            if self.aberrated:
                xi = pupil_mm.x / radius_mm
                eta = pupil_mm.y / radius_mm
                slope_x -= horner(self.slope_x, xi, eta)
                slope_y -= horner(self.slope_y, xi, eta)
            d_local = dr.normalize(mi.Vector3f(slope_x, slope_y, 1.0))
            inv_dz = dr.rcp(d_local.z)
            if scattered is not None:
                # the chief ray turned by the GSF's angle; from the pupil's centre
                chief = mi.Frame3f(dr.normalize(mi.Vector3f(near_p.x * inv_z,
                                                            near_p.y * inv_z, 1.0)))
                theta = self._scatter_angle(scatter_v)
                sin_t, cos_t = dr.sincos(theta)
                sin_p, cos_p = dr.sincos(dr.two_pi * aperture_sample.x)
                turned = chief.to_world(mi.Vector3f(sin_t * cos_p, sin_t * sin_p, cos_t))
                d_local = dr.select(scattered, turned, d_local)
                u = dr.select(scattered, mi.Point2f(0.0), u)
                inv_dz = dr.select(scattered, 1.0, inv_dz)  # near clip along the ray
            to_world = self.world_transform()
            ray = mi.Ray3f()
            ray.time = time
            ray.d = to_world @ d_local
            ray.o = to_world @ mi.Point3f(u.x, u.y, 0.0)
            ray.o += ray.d * (self.near_clip * inv_dz)
            ray.maxt = (self.far_clip - self.near_clip) * inv_dz
            return ray, weight

        def sample_ray_differential(self, time, wavelength_sample, position_sample,
                                    aperture_sample, active=True):
            ray, weight = self.sample_ray(time, wavelength_sample, position_sample,
                                          aperture_sample, active)
            return mi.RayDifferential3f(ray), weight

        def bbox(self):
            return mi.ScalarBoundingBox3f(self.world_transform().translation())

        def to_string(self):
            return (f"VrrEyeSensor[pupil_diameter_mm={self.pupil_diameter_mm:g}, "
                    f"chromatic={self.chromatic}, "
                    f"focus_distance_m={self.focus_distance_m:g}, "
                    f"eye={getattr(self.eye, 'name', None)!r}, "
                    f"stiles_crawford_rho={self.stiles_crawford_rho:g}, "
                    f"scatter_fraction={self.scatter_fraction:g}, fov_x={self.fov_x:g}]")

    return VrrEyeSensor
