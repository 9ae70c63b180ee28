<?xml version="1.0" encoding="utf-8"?>
<!--
  Night road (vrr issue 25): a two-lane road at night, in physical units. Emitters are given as
  luminance: an RGB radiance of (L, L, L) is L cd/m^2 (vrr reads the image's linear RGB as
  luminance, Y = 0.2126 R + 0.7152 G + 0.0722 B), and the EXR says so (vrr.units). Sky
  0.003 cd/m^2; street-lamp luminaires 1e4 cd/m^2 (0.6 m x 0.3 m, 8 m up: about 1800 cd down,
  the road lit to about 0.5 cd/m^2 as in class M road lighting); the oncoming car's headlamp
  lenses 1e5 cd/m^2 (16 cm disks, about 2000 cd towards the eye: 0.5 lx each at 60 m); our own
  low beams (spots of 15000 cd, the E posts' light, about 1-15 cd/m^2 on the white plates).

  Units: metres. The eye is a driver's, 1.2 m above the road at the origin looking along +z,
  +y up; world +x is the patient's LEFT (Mitsuba shows camera +x on the image's left). We drive
  on the right: our lane is x in [-1.75, 1.75], the centre line at x = 1.75, the oncoming lane
  beyond it. E posts on the right verge (x = -2.6) at 15, 30 and 60 m, each E 40 arcmin tall
  (20/160); named focus targets E15, E30, E60 and car (the oncoming car, 60 m).

  vrr render night-road -o night.exr, at a pitch of 2 arcmin: a 21 x 12 degree field
-->
<scene version="3.0.0">
    <default name="width" value="640"/>
    <default name="height" value="360"/>
    <default name="spp" value="64"/>
    <default name="max_depth" value="3"/>
    <!-- what the colour values are in (vrr writes it to the EXR as vrr.units) -->
    <default name="units" value="cd/m^2"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <!-- 2 atan(320 tan 2') : 2 arcmin per pixel at the centre for width 640 -->
        <float name="fov" value="21.3121"/>
        <string name="fov_axis" value="x"/>
        <float name="near_clip" value="0.01"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="component_format" value="float32"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- night sky, 0.003 cd/m^2 (misses: depth +inf) -->
    <emitter type="constant">
        <rgb name="radiance" value="0.0025, 0.003, 0.004"/>
    </emitter>

    <bsdf type="diffuse" id="asphalt"><rgb name="reflectance" value="0.08, 0.08, 0.08"/></bsdf>
    <bsdf type="diffuse" id="grass"><rgb name="reflectance" value="0.05, 0.08, 0.04"/></bsdf>
    <bsdf type="diffuse" id="paint"><rgb name="reflectance" value="0.6, 0.6, 0.55"/></bsdf>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.8, 0.8"/></bsdf>
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0.03, 0.03, 0.03"/></bsdf>
    <bsdf type="diffuse" id="metal"><rgb name="reflectance" value="0.2, 0.2, 0.2"/></bsdf>
    <bsdf type="diffuse" id="carbody"><rgb name="reflectance" value="0.05, 0.05, 0.06"/></bsdf>

    <!-- the road, 7 m wide, from 1 m to 400 m, 1.2 m below the eye; verges to 60 m aside -->
    <shape type="rectangle" id="road">
        <transform name="to_world">
            <scale x="3.5" y="199.5"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.75" y="-1.2" z="200.5"/>
        </transform>
        <ref id="asphalt"/>
    </shape>
    <shape type="rectangle" id="verge">
        <transform name="to_world">
            <scale x="60" y="200"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.75" y="-1.201" z="200"/>
        </transform>
        <ref id="grass"/>
    </shape>
    <shape type="rectangle" id="centre_line">
        <transform name="to_world">
            <scale x="0.06" y="199.5"/>
            <rotate x="1" angle="-90"/>
            <translate x="1.75" y="-1.199" z="200.5"/>
        </transform>
        <ref id="paint"/>
    </shape>
    <!-- street lamp at 20 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_20">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="20"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_20">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="20"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- street lamp at 50 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_50">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="50"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_50">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="50"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- street lamp at 80 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_80">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="80"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_80">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="80"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- street lamp at 110 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_110">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="110"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_110">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="110"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- street lamp at 140 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_140">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="140"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_140">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="140"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- street lamp at 170 m: pole 8 m, luminaire 1e4 cd/m^2 facing down -->
    <shape type="cube" id="pole_170">
        <transform name="to_world">
            <scale x="0.08" y="4" z="0.08"/>
            <translate x="-4" y="2.8" z="170"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <shape type="rectangle" id="lamp_170">
        <transform name="to_world">
            <scale x="0.3" y="0.15"/>
            <rotate x="1" angle="90"/>
            <translate x="-3.7" y="6.75" z="170"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="10000, 9500, 8500"/></emitter>
    </shape>
    <!-- the oncoming car, 60 m ahead in the other lane: body and two headlamp lenses -->
    <shape type="cube" id="target:car">
        <transform name="to_world">
            <scale x="0.9" y="0.7" z="2.2"/>
            <translate x="3.5" y="-0.45" z="60.2"/>
        </transform>
        <ref id="carbody"/>
    </shape>
    <shape type="disk" id="headlamp_0">
        <transform name="to_world">
            <scale value="0.08"/>
            <rotate y="1" angle="180"/>
            <translate x="2.85" y="-0.55" z="57.99"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="100000, 100000, 100000"/></emitter>
    </shape>
    <shape type="disk" id="headlamp_1">
        <transform name="to_world">
            <scale value="0.08"/>
            <rotate y="1" angle="180"/>
            <translate x="4.15" y="-0.55" z="57.99"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="100000, 100000, 100000"/></emitter>
    </shape>
    <emitter type="spot">
        <!-- our low beam: 15000 cd, aimed 1 % down -->
        <rgb name="intensity" value="15000, 15000, 14000"/>
        <float name="cutoff_angle" value="30"/>
        <float name="beam_width" value="18"/>
        <transform name="to_world">
            <lookat origin="-0.6, -0.55, 0.5" target="-0.6, -0.95, 40.5" up="0, 1, 0"/>
        </transform>
    </emitter>
    <emitter type="spot">
        <!-- our low beam: 15000 cd, aimed 1 % down -->
        <rgb name="intensity" value="15000, 15000, 14000"/>
        <float name="cutoff_angle" value="30"/>
        <float name="beam_width" value="18"/>
        <transform name="to_world">
            <lookat origin="0.6, -0.55, 0.5" target="0.6, -0.95, 40.5" up="0, 1, 0"/>
        </transform>
    </emitter>
    <!-- E15: E 0.1745 m tall (40 arcmin, 20/160) at 15 m on the right verge -->
    <shape type="ply" id="target:E15">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.17454"/>
            <translate x="-2.6" y="-0.2" z="15"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_E15">
        <transform name="to_world">
            <scale value="0.09973"/>
            <rotate y="1" angle="180"/>
            <translate x="-2.6" y="-0.2" z="15.00925"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_E15">
        <transform name="to_world">
            <scale x="0.0187" y="0.4501" z="0.0187"/>
            <translate x="-2.6" y="-0.7499" z="15.0409"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <!-- E30: E 0.3491 m tall (40 arcmin, 20/160) at 30 m on the right verge -->
    <shape type="ply" id="target:E30">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.34908"/>
            <translate x="-2.6" y="-0.2" z="30"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_E30">
        <transform name="to_world">
            <scale value="0.19947"/>
            <rotate y="1" angle="180"/>
            <translate x="-2.6" y="-0.2" z="30.01850"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_E30">
        <transform name="to_world">
            <scale x="0.0275" y="0.4003" z="0.0275"/>
            <translate x="-2.6" y="-0.7997" z="30.0619"/>
        </transform>
        <ref id="metal"/>
    </shape>
    <!-- E60: E 0.6982 m tall (40 arcmin, 20/160) at 60 m on the right verge -->
    <shape type="ply" id="target:E60">
        <string name="filename" value="../meshes/letter_E.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.69816"/>
            <translate x="-2.6" y="-0.2" z="60"/>
        </transform>
        <ref id="black"/>
    </shape>
    <shape type="rectangle" id="sign_E60">
        <transform name="to_world">
            <scale value="0.39893"/>
            <rotate y="1" angle="180"/>
            <translate x="-2.6" y="-0.2" z="60.03700"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="post_E60">
        <transform name="to_world">
            <scale x="0.0449" y="0.3005" z="0.0449"/>
            <translate x="-2.6" y="-0.8995" z="60.1038"/>
        </transform>
        <ref id="metal"/>
    </shape>
</scene>
