<?xml version="1.0" encoding="utf-8"?>
<!--
  Road to Point RAYS (Barsky et al., "RAYS: Render As You See"): a small-scale road seen
  from an eye 6 mm above it, with dashed lane marks on both sides and posts carrying letter-E
  signs 5.25 mm tall (on 6 mm white plates, 5.5 mm beside the road's centre line, placed so
  that no sign hides a farther one). Each E subtends 5 arcmin x 1, 2, 4, 8, 16, 32 (20/20 ... 20/640), so at
  0.5 arcmin per pixel the Es are 10, 20, 40, 80, 160, 320 pixels tall. Sky at infinity.

  Units: metres. Eye at the origin looking along +z, +y up; world +x is the patient's LEFT
  (Mitsuba shows camera +x on the image's left). Named focus targets: the shapes with
  id="target:NAME" (vrr.render.targets, vrr render stores them in the EXR).

  Plain Mitsuba: mitsuba -o road.exr scenes/road.xml   (fov matches 0.5' at width 1024)
  vrr:           vrr render road -o road.exr   (from any folder)
-->
<scene version="3.0.0">
    <default name="width" value="1024"/>
    <default name="height" value="768"/>
    <default name="spp" value="256"/>
    <default name="ambient_weight" value="0"/>
    <default name="max_depth" value="4"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <!-- 2 atan(512 tan 0.5') : 0.5 arcmin per pixel at the centre for width 1024 -->
        <float name="fov" value="8.5176"/>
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

    <!-- light: sun from above, behind the left shoulder, and a blue sky (misses: depth +inf) -->
    <emitter type="directional">
        <vector name="direction" x="-0.3" y="-1" z="0.6"/>
        <rgb name="irradiance" value="2.5, 2.4, 2.2"/>
    </emitter>
    <!-- ambient_weight 0: next-event estimation always aims at the directional light (exact
         but for its shadow); the constant light is found by the diffuse surfaces' cosine
         sampling, which suits it. 1 (Mitsuba's default) sends half the light samples to the
         constant light, and the directional light's share then flickers: most of a render's
         noise (vrr bench noise) -->
    <emitter type="constant">
        <float name="sampling_weight" value="$ambient_weight"/>
        <rgb name="radiance" value="0.45, 0.62, 0.95"/>
    </emitter>

    <bsdf type="diffuse" id="asphalt"><rgb name="reflectance" value="0.12, 0.12, 0.12"/></bsdf>
    <bsdf type="diffuse" id="grass"><rgb name="reflectance" value="0.12, 0.30, 0.08"/></bsdf>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.85, 0.85, 0.85"/></bsdf>
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0.01, 0.01, 0.01"/></bsdf>
    <bsdf type="diffuse" id="wood"><rgb name="reflectance" value="0.35, 0.22, 0.10"/></bsdf>
    <bsdf type="diffuse" id="lane">
        <!-- dashes 2 mm long every 4 mm: checkerboard of one half-column (u < 0.5) -->
        <texture type="checkerboard" name="reflectance">
            <rgb name="color0" value="0.9, 0.9, 0.85"/>
            <rgb name="color1" value="0.12, 0.12, 0.12"/>
            <transform name="to_uv">
                <scale x="0.5" y="1492.5"/>
            </transform>
        </texture>
    </bsdf>

    <!-- road: 7 mm wide, from 2 cm to 6 m, 6 mm below the eye; ground beyond it to 60 m -->
    <shape type="rectangle" id="road">
        <transform name="to_world">
            <scale x="0.0035" y="2.99"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="-0.006" z="3.01"/>
        </transform>
        <ref id="asphalt"/>
    </shape>
    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale x="5" y="30"/>
            <rotate x="1" angle="-90"/>
            <translate x="0" y="-0.00601" z="30"/>
        </transform>
        <ref id="grass"/>
    </shape>
    <shape type="rectangle" id="lane_left">
        <!-- 0.3 mm wide dashed line along the left edge, 2 cm to 5.99 m (length 5.97 m) -->
        <transform name="to_world">
            <scale x="0.00015" y="2.985"/>
            <rotate x="1" angle="-90"/>
            <translate x="0.0031" y="-0.005995" z="3.005"/>
        </transform>
        <ref id="lane"/>
    </shape>
    <shape type="rectangle" id="lane_right">
        <!-- 0.3 mm wide dashed line along the right edge, 2 cm to 5.99 m (length 5.97 m) -->
        <transform name="to_world">
            <scale x="0.00015" y="2.985"/>
            <rotate x="1" angle="-90"/>
            <translate x="-0.0031" y="-0.005995" z="3.005"/>
        </transform>
        <ref id="lane"/>
    </shape>

    <!-- 20/20: E 5.25 mm tall at 3.6096 m (right of the road) -->
    <shape type="ply" id="target:20/20">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="-0.0055" y="0" z="3.6096"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_20">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="-0.0055" y="0" z="3.60988"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_20">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="-0.0055" y="-0.0045" z="3.61023"/>
        </transform>
        <ref id="wood"/>
    </shape>

    <!-- 20/40: E 5.25 mm tall at 1.8048 m (left of the road) -->
    <shape type="ply" id="target:20/40">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="0.0055" y="0" z="1.8048"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_40">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="0.0055" y="0" z="1.80507"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_40">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="0.0055" y="-0.0045" z="1.80542"/>
        </transform>
        <ref id="wood"/>
    </shape>

    <!-- 20/80: E 5.25 mm tall at 0.9024 m (right of the road) -->
    <shape type="ply" id="target:20/80">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="-0.0055" y="0" z="0.9024"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_80">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="-0.0055" y="0" z="0.90266"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_80">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="-0.0055" y="-0.0045" z="0.90301"/>
        </transform>
        <ref id="wood"/>
    </shape>

    <!-- 20/160: E 5.25 mm tall at 0.4512 m (left of the road) -->
    <shape type="ply" id="target:20/160">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="0.0055" y="0" z="0.4512"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_160">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="0.0055" y="0" z="0.45145"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_160">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="0.0055" y="-0.0045" z="0.45180"/>
        </transform>
        <ref id="wood"/>
    </shape>

    <!-- 20/320: E 5.25 mm tall at 0.2256 m (right of the road) -->
    <shape type="ply" id="target:20/320">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="-0.0055" y="0" z="0.2256"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_320">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="-0.0055" y="0" z="0.22585"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_320">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="-0.0055" y="-0.0045" z="0.22620"/>
        </transform>
        <ref id="wood"/>
    </shape>

    <!-- 20/640: E 5.25 mm tall at 0.1128 m (left of the road) -->
    <shape type="ply" id="target:20/640">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.00525"/>
            <translate x="0.0055" y="0" z="0.1128"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_20_640">
        <transform name="to_world">
            <scale value="0.003"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <translate x="0.0055" y="0" z="0.11305"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_20_640">
        <transform name="to_world">
            <scale x="0.0003" y="0.0015" z="0.0003"/>
            <translate x="0.0055" y="-0.0045" z="0.11340"/>
        </transform>
        <ref id="wood"/>
    </shape>
</scene>
