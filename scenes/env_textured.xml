<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "env_textured": a checkerboard-textured floor, a diffuse sphere and a
  rough-plastic sphere lit only by an environment map. The map is a procedural HDR sky
  (a blue-to-white gradient and a small bright sun) that lowdisc.benchmark_scenes.sky_map
  writes at run time; $envmap is its path. Path traced to depth 8.
  Parameters: $sampler, $spp, $width, $height, $max_depth, $envmap.
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="64"/>
    <default name="height" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.4, 4" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="envmap">
        <string name="filename" value="$envmap"/>
        <float name="scale" value="1"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.7, 0.5"/>
                <rgb name="color1" value="0.1, 0.2, 0.1"/>
                <transform name="to_uv"><scale value="16"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.6, 0.5, 0.1"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.1"/>
            <rgb name="diffuse_reflectance" value="0.2, 0.3, 0.7"/>
        </bsdf>
    </shape>
</scene>
