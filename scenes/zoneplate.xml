<?xml version="1.0" encoding="utf-8"?>
<!--
  Circular zone plate f = (1 + cos(k r^2)) / 2, k = pi / width (Doi, Yamaguchi and Chiba
  1997, section 4), rendered so that each pixel is the pattern's average over its square:
  the `zoneplate` texture (lowdisc.mitsuba_plugins.textures) is the radiance of an area emitter on
  a rectangle that an orthographic film sees edge to edge, emission only, box filter (each
  sample counts only in its own pixel). Exact reference: lowdisc.references.zoneplate.

  Geometry: the rectangle spans [-width, width] x [-height, height] in world x, y; the
  sensor's film spans [-1, 1] x [-1/aspect, 1/aspect] in camera space, scaled by width,
  the same region. The camera looks down -z with +y up, so film row 0 is the top (v = 1).

  Load after mi.set_variant(...) and lowdisc.register(), e.g.
  mi.load_file("scenes/zoneplate.xml", sampler="stratified", spp=16, width=128, height=128)
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="512"/>
    <default name="height" value="512"/>

    <!-- Only the emission seen directly: no light or BSDF samples (Mitsuba's path at
         max_depth=1 renders the same image but still draws, and computes, its light,
         BSDF and Russian-roulette samples inside its loop). -->
    <integrator type="lowdisc_direct">
        <integer name="emitter_samples" value="0"/>
        <integer name="bsdf_samples" value="0"/>
    </integrator>

    <sensor type="orthographic">
        <transform name="to_world">
            <scale x="$width" y="$width"/>
            <lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="luminance"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world">
            <scale x="$width" y="$height"/>
        </transform>
        <emitter type="area">
            <texture type="zoneplate" name="radiance">
                <integer name="width" value="$width"/>
                <integer name="height" value="$height"/>
            </texture>
        </emitter>
    </shape>
</scene>
