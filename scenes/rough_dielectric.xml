<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "rough_dielectric": a rough glass sphere (GGX, alpha 0.15) and a rough
  glass slab on a checkerboard floor under a rectangle light, path traced to depth 8. Each
  dielectric interaction draws a 1D sample (reflect or refract) and a 2D one (the
  microfacet normal): the case in which non-independent samplers were seen to break
  dielectrics (Mitsuba issue #1288). Parameters: $sampler, $spp, $width, $height, $max_depth.
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="64"/>
    <default name="height" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>

    <sensor type="perspective">
        <float name="fov" value="35"/>
        <transform name="to_world"><lookat origin="0, 1.6, 4.2" target="0, 0.45, 0" up="0, 1, 0"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="90"/><translate value="0.4, 3, 0.3"/></transform>
        <emitter type="area"><rgb name="radiance" value="14, 13, 12"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.08, 0.09, 0.12"/></emitter>

    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.75, 0.75, 0.72"/>
                <rgb name="color1" value="0.15, 0.18, 0.25"/>
                <transform name="to_uv"><scale value="8"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.35, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.15"/>
            <float name="int_ior" value="1.5"/>
        </bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.3, 0.4, 0.08"/><rotate y="1" angle="25"/><translate value="0.65, 0.4, -0.3"/></transform>
        <bsdf type="roughdielectric">
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
            <float name="int_ior" value="1.33"/>
        </bsdf>
    </shape>
</scene>
