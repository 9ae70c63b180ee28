<?xml version="1.0" encoding="utf-8"?>
<!--
  Four cubes (RAYS, Barsky et al.): white, red, green and blue cubes whose front faces are at
  10, 20, 30 and 40 cm from the eye, each 1.43 degrees wide (side = distance / 40), overlapping
  in view so that depth edges exist, in front of a neutral grey backdrop at 60 cm.

  Units: metres. Eye at the origin looking along +z, +y up; world +x is the patient's LEFT
  (image left). Named focus targets: white, red, green, blue, backdrop (id="target:NAME").

  Plain Mitsuba: mitsuba -o cubes.exr scenes/cubes.xml   (fov matches 0.5' at width 640)
  vrr:           vrr render cubes -o cubes.exr   (from any folder)
-->
<scene version="3.0.0">
    <default name="width" value="640"/>
    <default name="height" value="480"/>
    <default name="spp" value="256"/>
    <default name="ambient_weight" value="0"/>
    <default name="max_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <!-- 2 atan(320 tan 0.5') : 0.5 arcmin per pixel at the centre for width 640 -->
        <float name="fov" value="5.3295"/>
        <string name="fov_axis" value="x"/>
        <float name="near_clip" value="0.001"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/>
        </transform>
        <sampler type="ldsampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="component_format" value="float32"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- key light from above and behind the eye's left shoulder, plus soft ambient -->
    <emitter type="directional">
        <vector name="direction" x="0.25" y="-0.5" z="1"/>
        <rgb name="irradiance" value="2.0, 2.0, 2.0"/>
    </emitter>
    <!-- ambient_weight 0: next-event estimation always aims at the directional light (exact
         but for its shadow); the constant light is found by the diffuse surfaces' cosine
         sampling, which suits it. 1 (Mitsuba's default) sends half the light samples to the
         constant light, and the directional light's share then flickers: most of a render's
         noise (vrr bench noise) -->
    <emitter type="constant">
        <float name="sampling_weight" value="$ambient_weight"/>
        <rgb name="radiance" value="0.25, 0.25, 0.25"/>
    </emitter>

    <shape type="rectangle" id="target:backdrop">
        <transform name="to_world">
            <scale value="0.1"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate z="0.6"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.35, 0.35, 0.35"/></bsdf>
    </shape>

    <!-- white: side 2.5 mm, front face at 0.1 m, centre -60' right -40' up -->
    <shape type="cube" id="target:white">
        <transform name="to_world">
            <scale value="0.00125"/>
            <translate x="0.001746" y="-0.001164" z="0.10125"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.80, 0.80, 0.80"/></bsdf>
    </shape>

    <!-- red: side 5 mm, front face at 0.2 m, centre -20' right -13' up -->
    <shape type="cube" id="target:red">
        <transform name="to_world">
            <scale value="0.0025"/>
            <translate x="0.001164" y="-0.000756" z="0.2025"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.80, 0.05, 0.05"/></bsdf>
    </shape>

    <!-- green: side 7.5 mm, front face at 0.3 m, centre +20' right +13' up -->
    <shape type="cube" id="target:green">
        <transform name="to_world">
            <scale value="0.00375"/>
            <translate x="-0.001745" y="0.001134" z="0.30375"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.05, 0.60, 0.05"/></bsdf>
    </shape>

    <!-- blue: side 10 mm, front face at 0.4 m, centre +60' right +40' up -->
    <shape type="cube" id="target:blue">
        <transform name="to_world">
            <scale value="0.005"/>
            <translate x="-0.006982" y="0.004654" z="0.405"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.05, 0.08, 0.80"/></bsdf>
    </shape>
</scene>
