<?xml version="1.0" encoding="utf-8"?>
<!--
  Any registered pattern (lowdisc.patterns.register) by name, rendered so that each pixel
  is the pattern's average over its square: the generic `lowdisc_pattern` texture
  (lowdisc.mitsuba_plugins.textures) looks the pattern up by $pattern and is the radiance of an
  area emitter on a rectangle that an orthographic film sees edge to edge, emission only,
  box filter. The same geometry as zoneplate.xml (whose comment explains it); a new pattern
  needs no scene file of its own.

  Load after mi.set_variant(...), lowdisc.register() and the pattern's registration, e.g.
  lowdisc.mitsuba_plugins.scenes.load_scene("pattern", pattern="ramp", sampler="sobol", spp=16,
  width=64, height=64)
-->
<scene version="3.0.0">
    <default name="sampler" value="independent"/>
    <default name="spp" value="64"/>
    <default name="width" value="512"/>
    <default name="height" value="512"/>
    <default name="pattern" value="zoneplate"/>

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
            <texture type="lowdisc_pattern" name="radiance">
                <string name="pattern" value="$pattern"/>
                <integer name="width" value="$width"/>
                <integer name="height" value="$height"/>
            </texture>
        </emitter>
    </shape>
</scene>
