<?xml version="1.0" encoding="utf-8"?>
<!--
  Mitsuba's Cornell box (mi.cornell_box(), transcribed), lit by its rectangle light, for the
  light-sampling study (Doi, Yamaguchi and Chiba 1997, section 5.1, done with rectangles as
  well as triangles). Direct illumination only (lowdisc_direct): the effect studied is how
  the light is sampled, so one bounce is all the scene needs. $light_sampling is
  "solid_angle" (Urena et al. 2013) or "area" (Mitsuba's own); $hide_emitters
  hides the directly visible light (the light study does, so that its error measures
  light sampling, not the antialiasing of the light's bright edges).

  mi.load_file("scenes/cornell_box.xml", sampler="sobol", spp=64) after lowdisc.register().
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="256"/>
    <default name="height" value="256"/>
    <default name="light_sampling" value="solid_angle"/>
    <default name="hide_emitters" value="false"/>

    <integrator type="lowdisc_direct">
        <string name="light_sampling" value="$light_sampling"/>
        <boolean name="hide_emitters" value="$hide_emitters"/>
    </integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="39.3077"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100"/>
        <transform name="to_world">
            <matrix value="-1 0 0 0  0 1 0 0  0 0 -1 3.9  0 0 0 1"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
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
