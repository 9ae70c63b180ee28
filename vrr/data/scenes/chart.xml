<?xml version="1.0" encoding="utf-8"?>
<!--
  Tumbling-E letter chart, black on white, face-on to the eye at distance_m. Four rows of five
  letters in 0.1 logMAR steps: the top row's letters are letter_mm tall, then x 0.794, 0.631,
  0.501. Letter spacing is one letter width, row spacing one (lower-row) letter height.
  Defaults: 2.909 mm at 1 m, so the rows are 20/40, 20/32, 20/25 and 20/20 (10', 8', 6.3', 5').
  Letter "right" means the E opens to the patient's right (the image's right).

  Units: metres (letter_mm in millimetres). Eye at the origin looking along +z, +y up.
  Named focus target: chart (the plate, at distance_m).

  vrr render chart -o chart.exr -D distance_m=0.4 -D letter_mm=1.164
-->
<scene version="3.0.0">
    <default name="width" value="640"/>
    <default name="height" value="480"/>
    <default name="spp" value="256"/>
    <default name="ambient_weight" value="0"/>
    <default name="distance_m" value="1.0"/>
    <default name="letter_mm" value="2.909"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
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

    <!-- even light from behind the eye: the chart is uniformly lit like a light box -->
    <emitter type="directional">
        <vector name="direction" x="0" y="0" z="1"/>
        <rgb name="irradiance" value="3.0, 3.0, 3.0"/>
    </emitter>
    <!-- ambient_weight 0: next-event estimation always aims at the directional light (exact
         but for its shadow); the constant light is found by the diffuse surfaces' cosine
         sampling, which suits it. 1 (Mitsuba's default) sends half the light samples to the
         constant light, and the directional light's share then flickers: most of a render's
         noise (vrr bench noise) -->
    <emitter type="constant">
        <float name="sampling_weight" value="$ambient_weight"/>
        <rgb name="radiance" value="0.2, 0.2, 0.2"/>
    </emitter>

    <bsdf type="diffuse" id="paper"><rgb name="reflectance" value="0.9, 0.9, 0.9"/></bsdf>
    <bsdf type="diffuse" id="ink"><rgb name="reflectance" value="0.02, 0.02, 0.02"/></bsdf>

    <!-- the plate: 20 x 16 top-row letters; transforms are in units of letter_mm, then mm -> m -->
    <shape type="rectangle" id="target:chart">
        <transform name="to_world">
            <scale x="10" y="8"/>
            <rotate y="1" angle="180"/>  <!-- face the eye (a rectangle faces +z) -->
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="paper"/>
    </shape>

    <!-- row 1: 20/40 at the defaults, letters 1.000 x letter_mm -->
    <shape type="ply" id="row1_1_right">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.0000"/>
            <rotate z="1" angle="0"/>
            <translate x="4.0000" y="1.9265" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row1_2_down">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.0000"/>
            <rotate z="1" angle="90"/>
            <translate x="2.0000" y="1.9265" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row1_3_up">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.0000"/>
            <rotate z="1" angle="270"/>
            <translate x="-0.0000" y="1.9265" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row1_4_left">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.0000"/>
            <rotate z="1" angle="180"/>
            <translate x="-2.0000" y="1.9265" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row1_5_down">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.0000"/>
            <rotate z="1" angle="90"/>
            <translate x="-4.0000" y="1.9265" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>

    <!-- row 2: 20/32 at the defaults, letters 0.794 x letter_mm -->
    <shape type="ply" id="row2_1_left">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.7943"/>
            <rotate z="1" angle="180"/>
            <translate x="3.1773" y="0.2350" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row2_2_right">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.7943"/>
            <rotate z="1" angle="0"/>
            <translate x="1.5887" y="0.2350" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row2_3_down">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.7943"/>
            <rotate z="1" angle="90"/>
            <translate x="-0.0000" y="0.2350" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row2_4_up">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.7943"/>
            <rotate z="1" angle="270"/>
            <translate x="-1.5887" y="0.2350" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row2_5_right">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.7943"/>
            <rotate z="1" angle="0"/>
            <translate x="-3.1773" y="0.2350" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>

    <!-- row 3: 20/25 at the defaults, letters 0.631 x letter_mm -->
    <shape type="ply" id="row3_1_up">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.6310"/>
            <rotate z="1" angle="270"/>
            <translate x="2.5238" y="-1.1086" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row3_2_left">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.6310"/>
            <rotate z="1" angle="180"/>
            <translate x="1.2619" y="-1.1086" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row3_3_right">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.6310"/>
            <rotate z="1" angle="0"/>
            <translate x="-0.0000" y="-1.1086" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row3_4_down">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.6310"/>
            <rotate z="1" angle="90"/>
            <translate x="-1.2619" y="-1.1086" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row3_5_left">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.6310"/>
            <rotate z="1" angle="180"/>
            <translate x="-2.5238" y="-1.1086" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>

    <!-- row 4: 20/20 at the defaults, letters 0.501 x letter_mm -->
    <shape type="ply" id="row4_1_down">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.5012"/>
            <rotate z="1" angle="90"/>
            <translate x="2.0047" y="-2.1759" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row4_2_up">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.5012"/>
            <rotate z="1" angle="270"/>
            <translate x="1.0024" y="-2.1759" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row4_3_left">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.5012"/>
            <rotate z="1" angle="180"/>
            <translate x="-0.0000" y="-2.1759" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row4_4_right">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.5012"/>
            <rotate z="1" angle="0"/>
            <translate x="-1.0024" y="-2.1759" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
    <shape type="ply" id="row4_5_up">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.5012"/>
            <rotate z="1" angle="270"/>
            <translate x="-2.0047" y="-2.1759" z="-0.05"/>
            <scale value="$letter_mm"/>
            <scale value="0.001"/>
            <translate z="$distance_m"/>
        </transform>
        <ref id="ink"/>
    </shape>
</scene>
