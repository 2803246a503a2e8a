<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "cornell": Mitsuba's Cornell box (mi.cornell_box(), transcribed) path
  traced to depth $max_depth (8): diffuse inter-reflection under a rectangle light.
  Parameters: $sampler, $spp, $width, $height, $max_depth.
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="64"/>
    <default name="height" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <matrix value="-1 0 0 0  0 1 0 0  0 0 -1 3.9  0 0 0 1"/>
        </transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <matrix value="0.23 0 0 0  0 0 -0.19 0.99  0 0.19 0 0.01  0 0 0 1"/>
        </transform>
        <ref id="white"/>
        <emitter type="area"><rgb name="radiance" value="18.387, 13.9873, 6.75357"/></emitter>
    </shape>

    <include filename="cornell_geometry.xml"/>
</scene>
