<?xml version="1.0" encoding="utf-8"?>
<!--
  Benchmark scene "glossy_small_light" (after Veach's multiple-importance test): four
  rough metal plates of roughness 0.02 to 0.3 tilted towards the camera, reflecting four
  sphere lights of radii 0.03 to 0.3 above them, in front of a rough-plastic back wall and
  floor that reflect the plates and each other (glossy inter-reflection); path traced to
  depth 8. Parameters: $sampler, $spp, $width, $height, $max_depth.
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="64"/>
    <default name="height" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>

    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world"><lookat origin="0, 2.2, 5" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="$sampler"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere"><point name="center" value="-1.2, 2.0, -1.2"/><float name="radius" value="0.03"/>
        <emitter type="area"><rgb name="radiance" value="400, 380, 360"/></emitter></shape>
    <shape type="sphere"><point name="center" value="-0.4, 2.0, -1.2"/><float name="radius" value="0.08"/>
        <emitter type="area"><rgb name="radiance" value="60, 55, 50"/></emitter></shape>
    <shape type="sphere"><point name="center" value="0.4, 2.0, -1.2"/><float name="radius" value="0.15"/>
        <emitter type="area"><rgb name="radiance" value="16, 15, 14"/></emitter></shape>
    <shape type="sphere"><point name="center" value="1.2, 2.0, -1.2"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="4, 3.8, 3.5"/></emitter></shape>

    <shape type="rectangle">
        <transform name="to_world"><scale value="1.6, 0.22, 1"/><rotate x="1" angle="-62"/><translate value="0, 0.25, 1.2"/></transform>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><float name="alpha" value="0.02"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.6, 0.22, 1"/><rotate x="1" angle="-50"/><translate value="0, 0.6, 0.6"/></transform>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><float name="alpha" value="0.06"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.6, 0.22, 1"/><rotate x="1" angle="-38"/><translate value="0, 0.95, 0"/></transform>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><float name="alpha" value="0.15"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.6, 0.22, 1"/><rotate x="1" angle="-26"/><translate value="0, 1.3, -0.6"/></transform>
        <bsdf type="roughconductor"><string name="material" value="Ag"/><float name="alpha" value="0.3"/></bsdf>
    </shape>

    <bsdf type="roughplastic" id="wall">
        <string name="distribution" value="ggx"/><float name="alpha" value="0.15"/>
        <rgb name="diffuse_reflectance" value="0.35, 0.35, 0.4"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/></transform>
        <ref id="wall"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="5, 3, 1"/><translate value="0, 3, -2.5"/></transform>
        <ref id="wall"/>
    </shape>
</scene>
