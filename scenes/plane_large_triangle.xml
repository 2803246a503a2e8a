<?xml version="1.0" encoding="utf-8"?>
<!--
  A diffuse plane (albedo 0.5, z = 0) under a large triangle light 0.25 above it (solid angles up to several sr, steep irradiance gradients near the light's edges).
  Nothing else is in the scene, so every pixel has an exact value: albedo / pi * radiance
  times Lambert's closed-form irradiance, averaged over the pixel's footprint
  (lowdisc.references.plane_light; lowdisc.mitsuba_plugins.scenes.plane_light_reference reads the
  geometry back from the loaded scene). An orthographic camera below the light looks
  straight down at [-1, 1]^2; direct illumination only (lowdisc_direct), grey, so the
  mono variants render it. $light_sampling: "solid_angle" (Arvo 1995) or "area".
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="128"/>
    <default name="height" value="128"/>
    <default name="light_sampling" value="solid_angle"/>

    <integrator type="lowdisc_direct">
        <string name="light_sampling" value="$light_sampling"/>
    </integrator>

    <sensor type="orthographic">
        <transform name="to_world">
            <lookat origin="0, 0, 0.1" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <!-- a grey scene, rendered in mono variants: one channel -->
            <string name="pixel_format" value="luminance"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="plane">
        <transform name="to_world"><scale x="4" y="4"/></transform>
        <bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf>
    </shape>

    <shape type="obj" id="light">
        <string name="filename" value="meshes/large_triangle_light.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf>
        <emitter type="area"><float name="radiance" value="1.0"/></emitter>
    </shape>
</scene>
