<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "thin_lens": a row of spheres on a checkerboard floor seen through a
  thin-lens camera (aperture radius 0.08, focused on the middle sphere): depth of field
  makes the image an integral over pixel and lens (Mitsuba draws the aperture sample right
  after the position in the pixel). Rectangle light and a dim constant sky; path traced to
  depth 8. Parameters: $sampler, $spp, $width, $height, $max_depth.
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="64"/>
    <default name="height" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>

    <sensor type="thinlens">
        <float name="fov" value="35"/>
        <float name="aperture_radius" value="0.08"/>
        <float name="focus_distance" value="4.3"/>
        <transform name="to_world"><lookat origin="0.6, 1.0, 4.2" target="0, 0.35, 0" up="0, 1, 0"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world"><scale value="0.7"/><rotate x="1" angle="90"/><translate value="0, 3, 0"/></transform>
        <emitter type="area"><rgb name="radiance" value="10, 10, 9"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.1, 0.1, 0.12"/></emitter>

    <shape type="rectangle">
        <transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.8, 0.8"/>
                <rgb name="color1" value="0.1, 0.1, 0.1"/>
                <transform name="to_uv"><scale value="24"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="-0.45, 0.3, 2.2"/><float name="radius" value="0.3"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.2"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0, 0.35, 0"/><float name="radius" value="0.35"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.8, 0.2"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="1.0, 0.35, -2.0"/><float name="radius" value="0.35"/>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><float name="alpha" value="0.05"/></bsdf>
    </shape>
</scene>
