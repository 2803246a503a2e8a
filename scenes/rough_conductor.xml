<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "rough_conductor": rough gold and copper spheres (GGX, alpha 0.1 and 0.3)
  in front of a rough aluminium back wall, on a diffuse floor, under a rectangle light;
  path traced to depth 8. Parameters: $sampler, $spp, $width, $height, $max_depth.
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
        <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="120"/><translate value="-0.8, 2.5, 1.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="20, 19, 17"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.05, 0.05, 0.06"/></emitter>

    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.5"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3, 2, 1"/><translate value="0, 2, -1.2"/></transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.6, 0.5, 0.2"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
        </bsdf>
    </shape>
</scene>
