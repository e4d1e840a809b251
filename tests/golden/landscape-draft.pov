// Terravolve landscape, POV-Ray 3.7. Generated; edit the genome, not this file.
#version 3.7;
#include "functions.inc"

// Sampling: terravolve render declares these for the quality it renders at;
// the values here are the ones this scene was written for.
#ifndef (TraceLevel) #declare TraceLevel = 3; #end
#ifndef (MediaSamples) #declare MediaSamples = 3; #end
#ifndef (MediaAALevel) #declare MediaAALevel = 1; #end

global_settings {
  assumed_gamma 1.0
  max_trace_level TraceLevel
  ambient_light rgb <0.455775, 0.3289, 0.359261>
}

// ---- camera: fixed for every genome --------------------------------------
camera {
  perspective
  location <0, 1800, 0>
  look_at <0, 900, 20000>
  angle 62
  right x*image_width/image_height
  scale 0.001
}
// How steeply the steepest camera ray (at the bottom middle of the picture)
// climbs or falls, as |d_y| of its unit direction: the terrain's max_gradient
// needs it, and it depends on the picture's shape (the angle is horizontal).
#declare CameraPitch = 0.0449697;
#declare HalfHeight = tan(radians(62/2))*image_height/image_width;
#declare CameraSteepness = (sin(CameraPitch) + HalfHeight*cos(CameraPitch))/sqrt(1 + HalfHeight*HalfHeight);

// ---- sun and sky (sun_elevation, sun_heading) ----------------------------
#declare SunDirection = <0.923513, 0.067708, 0.377543>;
// the sun lights the ground with shadows; the clouds get their own copy of it
// (below) without shadow rays, which would each march through the terrain

light_source {
  SunDirection*100000000
  rgb <0.657157, 0.412135, 0.254949>
  parallel
  point_at <0, 0, 0>
  media_interaction off
  scale 0.001
}

sky_sphere {
  pigment {
    gradient y
    color_map {
      [0.00 rgb <0.853257, 0.546338, 0.40243>]
      [0.241461 rgb <0.0582923, 0.111461, 0.316092>]
      [1.00 rgb <0.0582923, 0.111461, 0.316092>]
    }
  }
  // the glow around the sun: a power of the cosine of the angle to it
  pigment {
    function { pow(max(0, x*0.923513 + y*0.067708 + z*0.377543), 14.2923) }
    color_map {
      [0 rgbt <1, 0.711215, 0.438205, 1>]
      [1 rgbt <1, 0.711215, 0.438205, 0>]
    }
  }
}

// haze thickening towards the ground, coloured like the horizon (its
// distance and altitude are in kilometres: fog lives in world space)
fog {
  fog_type 2
  distance 60
  color rgb <0.853257, 0.546338, 0.40243>
  fog_offset 0
  fog_alt 2.5
}

// ---- terrain (terrain_height, terrain_spikes) ----------------------------
// Height in metres over the ground plan: a rolling lowland between about
// -1000 m and +600 m, and a ridged multifractal of the given height whose
// weight grows with distance from the camera and varies across the view.
// f_ridged_mf caches its octave weights from its first call, so H and the
// lacunarity stay fixed here and ruggedness goes through the gain instead.
// The noises are called directly (not through declared functions): each
// function call costs, and this one runs for every step of every ray.
// The mountain profile of a normalised ridge value r in 0..1: r itself
// (rounded) blended towards r*r (broad valleys, sharp peaks) by the
// sharpness; cheaper than pow(r, sharpness) and shaped much like it.
#declare Profile = function(r) { r*(0.521569 + 0.478431*r) }
#declare Height = function(x, z) {
  -1000 + 1600*f_noise3d(x*0.0000833333, 0, z*0.0000833333)
  + 8000
    * min(1, max(0, (z - 5000)/25000))
    * (0.25 + (1 - 0.25)
       * min(1, f_noise3d(x*0.000025 + 17.3, 0, z*0.000025 + 4.1)/0.84))
    * Profile(f_ridged_mf(x*0.0000416667, 0, z*0.0000416667, 0.9, 2.1, 5, 1.0, 1.69608, 2)
              /2.04)
}

#declare Sand = texture {
  pigment { rgb <0.361307, 0.571125, 0.838799> }
  finish { ambient 0.25 diffuse 0.75 }
}
#declare Grass = texture {
  pigment { rgb <0.215861, 0.376262, 0.590619> }
  finish { ambient 0.25 diffuse 0.7 }
}
#declare Rock = texture {
  pigment { rgb <0.00560539, 0.0368895, 0.104616> }
  finish { ambient 0.25 diffuse 0.8 }
}
// grass on gentle slopes, rock on steep ones (the slope pattern is 1 on flat
// ground and 0.5 on a vertical wall)
#declare Vegetation = texture {
  slope { y }
  turbulence 0.05
  texture_map {
    [0.00 Rock]
    [0.86 Rock]
    [0.91 Grass]
    [1.00 Grass]
  }
}
// by altitude: sand along the shore, then vegetation, then bare rock
#declare Ground = texture {
  gradient y
  turbulence 0.02
  texture_map {
    [0.00 Sand]
    [0.105172 Sand]
    [0.117258 Vegetation]
    [0.298822 Vegetation]
    [0.41968 Rock]
    [1.00 Rock]
  }
  scale 9929
  translate y*-1167
}

// The terrain the camera sees, in slices from near to far: one function, but
// each slice has its own tight box and max_gradient (the mountains, and so the
// steepness, grow with distance), so rays through the gentle foreground march
// quickly; and a ray that has met the ground is not tested against the slices
// behind it (POV-Ray's bounding boxes skip them: see World scale above).
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - Height(x*1000, z*1000)*0.001 }
  contained_by { box { <-110, -0.164745, 0>, <110, 0.63364, 5.1> } }
  max_gradient CameraSteepness + 0.20716
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  texture { Ground scale 0.001 }
  no_shadow
  no_reflection
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - Height(x*1000, z*1000)*0.001 }
  contained_by { box { <-110, -0.164745, 4.9>, <110, 2.26564, 10.1> } }
  max_gradient CameraSteepness + 0.284015
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  texture { Ground scale 0.001 }
  no_shadow
  no_reflection
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - Height(x*1000, z*1000)*0.001 }
  contained_by { box { <-110, -0.164745, 9.9>, <110, 4.71364, 17.6> } }
  max_gradient CameraSteepness + 0.669074
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  texture { Ground scale 0.001 }
  no_shadow
  no_reflection
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - Height(x*1000, z*1000)*0.001 }
  contained_by { box { <-110, -0.164745, 17.4>, <110, 8.761, 30.2> } }
  max_gradient CameraSteepness + 1.36953
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  texture { Ground scale 0.001 }
  no_shadow
  no_reflection
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - Height(x*1000, z*1000)*0.001 }
  contained_by { box { <-110, -0.164745, 30>, <110, 8.761, 140> } }
  max_gradient CameraSteepness + 2.36115
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  texture { Ground scale 0.001 }
  no_shadow
  no_reflection
}

// Its stand-in for shadows and reflections in the water: the same height
// function sampled on a 600 x 400 grid (a height field traces several
// times faster than the isosurface), lowered a little so that it never rises
// through the terrain it stands for and shades it by mistake.
height_field {
  function 600, 400 {
    (Height(-110000 + x*220000, 140000*(1 - y)) - 165 - -1166)
    / 9927
  }
  smooth
  texture { Ground }
  no_image
  scale <220000, 9927, 140000>
  translate <-110000, -1166, 0>
  scale 0.001
}

// ---- water (water_level, water_waves, water_roughness) -------------------
plane {
  y, -162.745
  texture {
    pigment { rgb <0.01, 0.04, 0.06> }
    normal {
      average
      normal_map {
        [1 bumps 0.142857 scale <360, 360, 126>]
        [1 bumps 0.258824 scale 120]
      }
    }
    finish {
      ambient 0 diffuse 0.153529
      specular 0.4 roughness 0.00717647
      reflection { 0.118941, 0.663647 falloff 3 }
    }
  }
  scale 0.001
}

// ---- clouds (cloud_altitude, cloud_depth, cloud_density, cloud_mix) ------
light_group {
light_source {
  SunDirection*100000000
  rgb <0.657157, 0.412135, 0.254949>
  parallel
  point_at <0, 0, 0>
  shadowless
  scale 0.001
}
box {
  <-160000, 14352.9, -160000>, <160000, 14462.7, 160000>
  hollow
  texture { pigment { rgbt 1 } }
  interior {
    media {
      method 3
      intervals 1
      samples MediaSamples
      jitter 0
      aa_level MediaAALevel
      aa_threshold 0.1
      // brighter than single scattering alone (clouds scatter light many times)
      // at the same optical depth, plus the sky's light from all around;
      // per kilometre of world space, like the haze's distance
      scattering { 5, rgb 137.059 eccentricity 0.3 extinction 0.333333 }
      emission rgb <7.28792, 5.25917, 5.74465>
      // coverage and turbulence from cloud_mix
      density {
        bozo
        turbulence 0.791765
        octaves 5
        omega 0.55
        lambda 2.2
        color_map {
          [0.00 rgb 0]
          [0.335686 rgb 0]
          [0.515686 rgb 1]
          [1.00 rgb 1]
        }
        scale <9000, 3000, 9000>
      }
      // thinning towards the top and bottom of the slab
      density {
        gradient y
        color_map {
          [0.00 rgb 0]
          [0.25 rgb 1]
          [0.60 rgb 1]
          [1.00 rgb 0]
        }
        scale 109.804
        translate y*14352.9
      }
    }
  }
  scale 0.001
}
  global_lights off
}
