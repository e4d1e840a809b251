// Terravolve landscape, POV-Ray 3.7. Generated; edit the genome, not this file.
#version 3.7;
#include "functions.inc"

// The scene is the same at every quality: a draft differs from its final
// picture only in anti-aliasing (POV-Ray's options), never in its light,
// clouds or water. No detail is finer than a pixel resolves at its distance
// (the water's normals and the clouds fade out with distance), so a picture
// without anti-aliasing does not sparkle.
global_settings {
  assumed_gamma 1.0
  max_trace_level 8
  ambient_light rgb <0.438824, 0.326764, 0.369998>
}

// ---- camera: the paper's, fixed; the landscape's looks up at a taller relief ----
camera {
  perspective
  location <0, 1800, 0>
  look_at <0, 1800, 20000>
  angle 45
  right x*image_width/image_height
  scale 0.001
}
// How steeply the steepest camera ray (at the bottom middle of the picture, or
// the top middle of a camera looking up) climbs or falls, as |d_y| of its unit
// direction: the terrain's max_gradient needs it, and it depends on the picture's
// shape (the angle is horizontal).
#declare CameraPitch = 0;
#declare HalfHeight = tan(radians(45/2))*image_height/image_width;
#declare CameraSteepness = (abs(sin(CameraPitch)) + HalfHeight*cos(CameraPitch))/sqrt(1 + HalfHeight*HalfHeight);
// The angle one pixel spans, and the distance (metres) beyond which a pattern of
// a given size L on the ground is smaller than a pixel seen at a grazing angle
// from the camera's height: sqrt(L x altitude / pixel angle).
#declare PixelAngle = radians(45)/image_width;
#macro Resolved(L) sqrt((L)*1800/PixelAngle) #end
// The distance within which a pattern of size L on a slope facing the camera
// spans two pixels or more.
#macro Facing(L) ((L)/(2*PixelAngle)) #end

// ---- sun and sky (sun_elevation, sun_heading) ----------------------------
// The sun casts shadows (the terrain's own: see the terrain below); the sky lights what
// it leaves in shadow, as Terragen's classic renderer does: shadowless parallel lights
// from above (the sky's dome, bluish) and from low opposite the sun (light bounced
// off the sunlit ground and the sky's far side, warm), so slopes turned from the sun
// keep their form instead of one flat ambient tone; the constant ambient is small.
#declare SunDirection = <0.777942, 0.0787661, 0.62338>;
#macro Sun(Shadows)
light_source {
  SunDirection*100000000
  rgb <3.34143, 2.15292, 1.38111>
  parallel
  point_at <0, 0, 0>
  #if (!Shadows) shadowless #end
  scale 0.001
}
#end
#macro SkyLights()
light_source {
  <0.25708, 0.944178, 0.206004>*100000000
  rgb <0.399467, 0.488, 0.821332>
  parallel
  point_at <0, 0, 0>
  shadowless
  scale 0.001
}
light_source {
  <-0.747249, 0.288229, -0.598785>*100000000
  rgb <0.681568, 0.496414, 0.474479>
  parallel
  point_at <0, 0, 0>
  shadowless
  scale 0.001
}
// a fill from the camera's side (the landscape profile's): the slopes the camera sees
light_source {
  <0, 0.35, -0.93675>*100000000
  rgb <0.388118, 0.30094, 0.305175>
  parallel
  point_at <0, 0, 0>
  shadowless
  scale 0.001
}
#end
Sun(true)
SkyLights()

sky_sphere {
  pigment {
    gradient y
    color_map {
      [0.00 rgb <0.824512, 0.542744, 0.420781>]
      [0.247058 rgb <0.0531372, 0.110784, 0.319214>]
      [1.00 rgb <0.0531372, 0.110784, 0.319214>]
    }
  }
  // the glow around the sun: a broad soft halo and a tighter aureole, each a power of
  // the cosine of the angle to it (no hot point: the water would mirror it as a column)
  pigment {
    function { pow(max(0, x*0.777942 + y*0.0787661 + z*0.62338), 5) }
    color_map {
      [0 rgbt <0.85, 0.614999, 0.388331, 1>]
      [1 rgbt <0.85, 0.614999, 0.388331, 0.65>]
    }
  }
  pigment {
    function { pow(max(0, x*0.777942 + y*0.0787661 + z*0.62338), 44.7056) }
    color_map {
      [0 rgbt <0.85, 0.614999, 0.388331, 1>]
      [1 rgbt <0.85, 0.614999, 0.388331, 0.25>]
    }
  }
}

// Aerial perspective (distances and altitudes in kilometres: fog lives in world space):
// the air, a ground fog thinning with height, so a ray into the sky meets a finite amount
// of it and the sky stays the sky. It is a filtering fog: it takes light away, red and
// green more than blue (the far ground turns blue and darker, not grey), and adds the
// air's colour: blue, whitened by the low air's dust and water, warmer the more the camera
// looks towards a low sun (the light it scatters forwards). One fog only: where a ray
// crosses the most low air, two fogs together came out brighter than either (a white line
// along the skyline).
fog {
  fog_type 2
  distance 600
  color rgbf <0.606453, 0.560564, 0.620586, 0.15>
  fog_offset 0
  fog_alt 3
}

// ---- clouds (cloud_altitude, cloud_depth, cloud_density, cloud_mix) ------
// Slices through one 3D cloud field, bottom to top (no media: the clouds do not
// depend on a sample count); each fades out far away, where its pattern would be
// finer than a pixel. They are not three planes every camera ray passes: a ray
// traced on through a transparent surface searches the terrain's slices again
// (a fifth of a picture's time, measured). Seen from a centre c, slice k lies at
// c + (p - c)(h_k - c_y)/(p_y - c_y) on the way to a point p beyond it, so one
// surface beyond the slices shows all three, layered nearest on top, as the
// planes would (only the haze between them differs). The camera sees them on a
// sphere around it far beyond the terrain, and on the terrain that rises above
// the cloud base (the slices in front of it); reflections see them on one plane
// at the lowest slice, from the camera's mirror image in the water (exact on calm
// water; a wave tilts a reflected ray by far less than a cloud's size over the
// slices' spacing). A camera at or above the lowest slice (a fly-over's frame can
// be) sees them as three planes.
// In metres, in the clouds' frame: fade_origin is the camera's ground point (empty
// when it stands over the origin), so the camera stands at <0, CloudCamera, 0> here.
#declare CloudCamera = 1800;
#declare CloudMirror = 2*-260.784 - CloudCamera;
#declare CloudValue = function {
  pattern {
    bozo
    turbulence 0.791765
    octaves 3
    omega 0.55
    lambda 2.2
    scale <9000, 3000, 9000>
  }
}
// How much cloud lies between a point of a slice and the sun: the field sampled a
// distance towards the sun (up through the layer above it, as far as the sun's slant
// takes it), 0 in clear air to 1 in a cloud's core. The slice is drawn with its lit
// colours where that is 0 and its shaded ones where it is 1: edges that face the sun
// are bright, the sides and bases turned from it dark, a cloud's body has volume.
#declare CloudShade = function(x, y, z, d) {
  min(1, max(0, (CloudValue(x + d*0.777942, y + d*0.0787661, z + d*0.62338) - 0.335686)/(0.515686 - 0.335686)))
}
#declare CloudSeen1 = texture {
  pigment {
    function { select(y - 10246.3, 0, 0, max(0, 1 - sqrt((x*x + z*z)*pow((10246.3 - CloudCamera)/(y - CloudCamera), 2) + 10246.3*10246.3)/(10*10246.3))) }
    pigment_map {
      [0.0 rgbt <0.9, 0.589827, 0.414614, 1>]
      [0.5 function { CloudShade(x*(10246.3 - CloudCamera)/(y - CloudCamera), 10246.3, z*(10246.3 - CloudCamera)/(y - CloudCamera), 929.412) }
           pigment_map {
             [0 function { CloudValue(x*(10246.3 - CloudCamera)/(y - CloudCamera), 10246.3, z*(10246.3 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.9, 0.589827, 0.414614, 1>]
                  [0.335686 rgbt <0.9, 0.589827, 0.414614, 1>]
                  [0.515686 rgbt <0.9, 0.589827, 0.414614, 0.868956>]
                  [1.00 rgbt <0.9, 0.589827, 0.414614, 0.669434>]
                }]
             [1 function { CloudValue(x*(10246.3 - CloudCamera)/(y - CloudCamera), 10246.3, z*(10246.3 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.82434, 0.562752, 0.476197, 1>]
                  [0.335686 rgbt <0.82434, 0.562752, 0.476197, 1>]
                  [0.515686 rgbt <0.82434, 0.562752, 0.476197, 0.868956>]
                  [1.00 rgbt <0.568126, 0.387842, 0.328189, 0.669434>]
                }]
           }]
    }
  }
  finish { ambient 0 diffuse 0 emission 1 }
}
#declare CloudSeen2 = texture {
  pigment {
    function { select(y - 10268.2, 0, 0, max(0, 1 - sqrt((x*x + z*z)*pow((10268.2 - CloudCamera)/(y - CloudCamera), 2) + 10268.2*10268.2)/(10*10268.2))) }
    pigment_map {
      [0.0 rgbt <0.9, 0.588997, 0.411057, 1>]
      [0.5 function { CloudShade(x*(10268.2 - CloudCamera)/(y - CloudCamera), 10268.2, z*(10268.2 - CloudCamera)/(y - CloudCamera), 819.608) }
           pigment_map {
             [0 function { CloudValue(x*(10268.2 - CloudCamera)/(y - CloudCamera), 10268.2, z*(10268.2 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.9, 0.588997, 0.411057, 1>]
                  [0.335686 rgbt <0.9, 0.588997, 0.411057, 1>]
                  [0.515686 rgbt <0.9, 0.588997, 0.411057, 0.868956>]
                  [1.00 rgbt <0.9, 0.588997, 0.411057, 0.669434>]
                }]
             [1 function { CloudValue(x*(10268.2 - CloudCamera)/(y - CloudCamera), 10268.2, z*(10268.2 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.876448, 0.596325, 0.497735, 1>]
                  [0.335686 rgbt <0.876448, 0.596325, 0.497735, 1>]
                  [0.515686 rgbt <0.876448, 0.596325, 0.497735, 0.868956>]
                  [1.00 rgbt <0.604038, 0.410981, 0.343033, 0.669434>]
                }]
           }]
    }
  }
  finish { ambient 0 diffuse 0 emission 1 }
}
#declare CloudSeen3 = texture {
  pigment {
    function { select(y - 10290.2, 0, 0, max(0, 1 - sqrt((x*x + z*z)*pow((10290.2 - CloudCamera)/(y - CloudCamera), 2) + 10290.2*10290.2)/(10*10290.2))) }
    pigment_map {
      [0.0 rgbt <0.9, 0.588198, 0.407634, 1>]
      [0.5 function { CloudShade(x*(10290.2 - CloudCamera)/(y - CloudCamera), 10290.2, z*(10290.2 - CloudCamera)/(y - CloudCamera), 709.804) }
           pigment_map {
             [0 function { CloudValue(x*(10290.2 - CloudCamera)/(y - CloudCamera), 10290.2, z*(10290.2 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.9, 0.588198, 0.407634, 1>]
                  [0.335686 rgbt <0.9, 0.588198, 0.407634, 1>]
                  [0.515686 rgbt <0.9, 0.588198, 0.407634, 0.868956>]
                  [1.00 rgbt <0.9, 0.588198, 0.407634, 0.669434>]
                }]
             [1 function { CloudValue(x*(10290.2 - CloudCamera)/(y - CloudCamera), 10290.2, z*(10290.2 - CloudCamera)/(y - CloudCamera)) }
                color_map {
                  [0.00 rgbt <0.9, 0.610271, 0.502201, 1>]
                  [0.335686 rgbt <0.9, 0.610271, 0.502201, 1>]
                  [0.515686 rgbt <0.9, 0.610271, 0.502201, 0.868956>]
                  [1.00 rgbt <0.645366, 0.437609, 0.360115, 0.669434>]
                }]
           }]
    }
  }
  finish { ambient 0 diffuse 0 emission 1 }
}

// ---- terrain (terrain_height, terrain_spikes) ----------------------------
// Height in metres over the ground plan: a rolling lowland between about
// -1000 m and +600 m, and a ridged multifractal of the given height whose
// weight grows with distance from the camera and varies across the view.
// f_ridged_mf caches its octave weights from its first call, so H and the
// lacunarity stay fixed here and ruggedness goes through the gain instead (at most
// 1.3: a higher gain puts the fine octaves in the valleys too, round humps with
// V-shaped notches between them). Its field is warped by two sines, so the ridges wind.
// The noises are called directly (not through declared functions): each
// function call costs, and this one runs for every step of every ray.
// Short of where the mountains begin the height is the lowland's alone: select()
// evaluates only the branch it takes, so the foreground's rays skip the mountains'
// noises (the same values: their weight there is 0). The mountains' weight is a
// smoothstep r^2 (3 - 2r) of the ramp's share r: it starts flat, with no seam.
// The mountain profile of a normalised ridge value r in 0..1: r itself
// (rounded) blended towards r*r (broad valleys, sharp peaks) by the
// sharpness; cheaper than pow(r, sharpness) and shaped much like it.
// The ranges vary the mountains' height across the view: a floor, then growing with a
// coarse noise up to its maximum.

#declare HeightMountains = function(r, n) {
  r*(0.166121177568 + 0.0485339649944*r)*(2500 + 8928.57142857*min(0.84, n))
}
// on the ramp, times its smoothstep s^2 (3 - 2s)
#declare HeightRampMountains = function(r, n, s) {
  r*(0.166121177568 + 0.0485339649944*r)*(2500 + 8928.57142857*min(0.84, n))*s*s*(3 - 2*s)
}
#declare Height = function(x, z) {
  -1000 + 1600*f_noise3d(x*0.0000833333 + 3.82744846902, 0, z*0.0000833333 + 2.8333322)
  + select(z - 2988, 0, select(z - 20916, HeightRampMountains(f_ridged_mf(x*0.0000416667 + 1.91372653098 + 0.0416667*sin(z*0.000261799 + 10.201166), 0, z*0.0000416667 + 1.4166678 + 0.0416667*sin(x*0.000261799 + 12.4242709906),
                0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.000025 + 18.448235, 0, z*0.000025 + 4.95), min(1, z*0.0000557786702365 - 0.166666666667)), HeightMountains(f_ridged_mf(x*0.0000416667 + 1.91372653098 + 0.0416667*sin(z*0.000261799 + 10.201166), 0, z*0.0000416667 + 1.4166678 + 0.0416667*sin(x*0.000261799 + 12.4242709906),
                0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.000025 + 18.448235, 0, z*0.000025 + 4.95))))
}

// Each ground colour varies around the gene's colour over patches of a few
// kilometres (fields, scree), and rock in strata a few hundred metres high: detail
// a pixel resolves at the distances where it shows, so no draft sparkles. These
// textures are used inside Ground, which is scaled to the ground's span (its map's
// pattern is the altitude in 0..1), and a map's transformations reach its textures:
// GroundMetres undoes them, so their patterns are in metres as written.
#declare GroundMetres = transform { translate -y*-1277 scale 1/12079 }
// Sand and grass are uneven: bumps of 150 m (dunes, clumps of vegetation) that fade out
// where a pixel no longer resolves them on ground seen at a grazing angle (as the
// water's waves), so the plains in front are not one flat colour.
#declare LowlandRoughness = normal {
  spherical normal_map { [0 bumps 0] [0.4 bumps 0.35 scale 150/(1.6*Resolved(150))] } scale 1.6*Resolved(150)
  transform { GroundMetres }
}
#declare Sand = texture {
  pigment { bozo scale 2500 color_map { [0 rgb <0.565475, 0.444591, 0.194551>*0.85] [1 rgb <0.565475, 0.444591, 0.194551>*1.08] } transform { GroundMetres } }
  normal { LowlandRoughness }
  finish { ambient 0.28 diffuse 0.75 }
}
// Wet sand: the band the water reaches, darker and a little glossy.
#declare WetSand = texture {
  pigment { bozo scale 2500 color_map { [0 rgb <0.565475, 0.444591, 0.194551>*0.55*0.9] [1 rgb <0.565475, 0.444591, 0.194551>*0.55] } transform { GroundMetres } }
  finish { ambient 0.28 diffuse 0.7 specular 0.2 roughness 0.02 }
}
#declare GrassFar = texture {
  pigment {
    bozo turbulence 0.6 scale 4000
    color_map { [0 rgb <0.276403, 0.340827, 0.0508103>*0.72] [0.5 rgb <0.276403, 0.340827, 0.0508103>] [1 rgb <0.276403, 0.340827, 0.0508103>*1.12] }
    transform { GroundMetres }
  }
  normal { LowlandRoughness }
  finish { ambient 0.28 diffuse 0.7 }
}
// Close to the camera, where a pixel resolves patches of 25 m (a large picture's
// near ground: a 1920 x 1080 picture's first 10 km, none of a 160 x 120 draft's), the grass has
// detail of that size too, tufts and bushes in its colour and its relief (it was a smeared
// blur there: the finest detail was the 150 m bumps); it fades into the plain grass with
// distance, and beyond that only the plain grass is computed.
#declare GrassNear = texture {
  pigment {
    average pigment_map {
      [3 bozo turbulence 0.6 scale 4000
         color_map { [0 rgb <0.276403, 0.340827, 0.0508103>*0.72] [0.5 rgb <0.276403, 0.340827, 0.0508103>] [1 rgb <0.276403, 0.340827, 0.0508103>*1.12] }]
      [1 bozo turbulence 0.8 octaves 4 scale 25
         color_map { [0 rgb <0.276403, 0.340827, 0.0508103>*0.6] [0.5 rgb <0.276403, 0.340827, 0.0508103>] [1 rgb <0.276403, 0.340827, 0.0508103>*1.3] }]
    }
    transform { GroundMetres }
  }
  // the 150 m bumps at the same strength (an average halves each; they fade out only far
  // beyond this texture's reach), with the fine ones
  normal {
    average normal_map {
      [1 bumps 0.7 scale 150]
      [1 spherical normal_map { [0 bumps 0] [0.4 bumps 0.5 scale 25/(1.6*Resolved(25))] } scale 1.6*Resolved(25)]
    }
    transform { GroundMetres }
  }
  finish { ambient 0.28 diffuse 0.7 }
}
#declare Grass = texture {
  function { min(1, sqrt(pow(x*12079 - 0, 2) + pow(y*12079 + -1277, 2)
            + pow(z*12079 - 0, 2))/(Resolved(25))) }
  texture_map { [0.6 GrassNear] [1 GrassFar] }
}
// Rock is rough: bumps of 300, 80 and 25 m, each fading out with distance where
// a pixel no longer resolves it (as the water's waves), so a larger picture shows
// finer rock where a draft shows the same slopes smooth.
#declare RockRoughness = normal {
  average
  normal_map {
    [1 spherical normal_map { [0 bumps 0] [0.4 bumps 0.9 scale 300/(1.6*Facing(300))] } scale 1.6*Facing(300)]
    [1 spherical normal_map { [0 bumps 0] [0.4 bumps 0.6 scale 80/(1.6*Facing(80))] } scale 1.6*Facing(80)]
    [1 spherical normal_map { [0 wrinkles 0] [0.4 wrinkles 0.45 scale 25/(1.6*Facing(25))] } scale 1.6*Facing(25)]
  }
  transform { GroundMetres }
}
// The rock's strata are tilted (a dip of about 28 degrees, across the view) and folded (a warp over
// kilometres), so they cross the contour lines instead of ringing the mountains; they
// show only where the rock is bare and steep (POV-Ray's slope of the surface itself):
// gentler rock is weathered, its colour in patches. Far off, where their bands (300 m,
// narrower where a slope turns them away) span less than two pixels, the strata fade into
// the weathered rock (from 0.6 of that distance): in a small picture they were stripes
// of one pixel, aliased into red bands across the far mountains.
#declare RockWeathered = pigment {
  bozo turbulence 0.5 scale 1200
  color_map { [0 rgb <0.0928552, 0.0708339, 0.065695>*0.8] [1 rgb <0.0928552, 0.0708339, 0.065695>*1.02] }
  transform { GroundMetres }
}
#declare Rock = texture {
  normal { RockRoughness }
  pigment {
    slope { y }
    pigment_map {
      [0.744444 function { min(1, sqrt(pow(x*12079 - 0, 2) + pow(y*12079 + -1277, 2)
            + pow(z*12079 - 0, 2))/(Facing(300))) }
        pigment_map {
          [0.6 gradient y
            warp { turbulence <0.25, 0.1, 0.25> octaves 3 lambda 2.2 omega 0.5 }
            scale <6, 1, 6>
            turbulence 0.3
            scale 900
            rotate <14, 0, -24>
            color_map { [0 rgb <0.0928552, 0.0708339, 0.065695>*0.78] [0.45 rgb <0.0928552, 0.0708339, 0.065695>*1.05] [0.7 rgb <0.0928552, 0.0708339, 0.065695>*0.9] [1 rgb <0.0928552, 0.0708339, 0.065695>*0.78] }
            transform { GroundMetres }]
          [1 RockWeathered]
        }]
      [0.811111 RockWeathered]
    }
  }
  finish { ambient 0.28 diffuse 0.8 }
}
// Scree at the foot of the rock: its fallen stones in patches, with the vegetation
// between them (half of each, so the way from grass to rock has no edge of its own).
#declare Scree = texture {
  normal { LowlandRoughness }
  pigment {
    bozo turbulence 0.4 scale 500
    color_map { [0 rgb (<0.0928552, 0.0708339, 0.065695>*0.6 + <0.276403, 0.340827, 0.0508103>*0.4)] [1 rgb (<0.0928552, 0.0708339, 0.065695>*0.3 + <0.276403, 0.340827, 0.0508103>*0.65)] }
    transform { GroundMetres }
  }
  finish { ambient 0.28 diffuse 0.75 }
}
// Snow, a little blue in its shadows, with drifts (the lowland's bumps).
#declare Snow = texture {
  pigment { bozo scale 3000 color_map { [0 rgb <0.8, 0.83, 0.88>*0.9] [1 rgb <0.8, 0.83, 0.88>] } transform { GroundMetres } }
  normal { LowlandRoughness }
  finish { ambient 0.28 diffuse 0.75 }
}
// The ground's steepness in degrees over 90 (0 flat, 1 a wall): the height's gradient
// over 60 m (the relief, not the rock's bumps), plus a noise of about
// +-9 degrees over patches of some hundred metres, so grass, scree and rock
// meet along wandering edges that run across the slopes rather than along them.
// (A pattern's value wraps around 1: it is kept within 0..0.999.)
// The gradient is the plane's through three heights 60 m from the point, north,
// south-west and south-east of it (a, b, c): three heights a shaded point, not four.
#declare GroundTilt = function(a, b, c) {
  sqrt(pow(c - b, 2)/3 + pow(2*a - b - c, 2)/9)/60
}
#declare GroundSteepness = function(x, z) {
  min(0.999, max(0, degrees(atan(GroundTilt(Height(x, z + 60),
                                            Height(x - 51.9615, z - 30),
                                            Height(x + 51.9615, z - 30))))
   + 9*2*(f_noise3d(x*0.00142857, 0, z*0.00142857)
                          + 0.5*f_noise3d(x*0.00555556, 0, z*0.00555556) - 0.75))/90)
}
// The altitude's noise, about -0.4..0.4 over bands some 1300 m and 430 m across (in
// the map's units: the ground's span).
#declare GroundJitter = function(x, y, z) {
  f_noise3d(x*9.29154, y*9.29154, z*9.29154)
  + 0.5*f_noise3d(x*28.0907, y*28.0907, z*28.0907) - 0.75
}
#declare GroundBand = function(f, n) {
  0.2*(min(1, max(0, (f + 0.0000662306*n - 0.0841675)/(0.0842636 - 0.0841675))) + min(1, max(0, (f + 0.0000576207*n - 0.0842636)/(0.0845947 - 0.0842636)))
       + min(1, max(0, (f + 0.0827883*n - 0.279576)/(0.403759 - 0.279576))) + min(1, max(0, (f + 0.099346*n - 0.486547)/(0.540359 - 0.486547))))
}
// grass on gentle slopes, scree at the foot of the rock, rock on steep slopes (by
// GroundSteepness: degrees, with a noise, in the ground's map units)
#declare Vegetation = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [23/90 Grass]
    [34/90 Scree]
    [43/90 Rock]
  }
}
// above the snow line snow lies where the slope holds it, rock shows on the cliffs
#declare SnowCover = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [38/90 Snow]
    [50/90 Rock]
  }
}
// by altitude (0..1 over the ground's span): wet sand at the water, sand along the
// shore, then vegetation, then bare rock, then snow
#declare Ground = texture {
  function { GroundBand(y - floor(y), GroundJitter(x, y, z)) }
  texture_map {
    [0 WetSand]
    [0.2 Sand]
    [0.4 Vegetation]
    [0.6 Rock]
    [0.8 SnowCover]
  }
  scale 12079
  translate y*-1277
}
// What the water mirrors (WaterMirror, below): each ground texture under a veil of the
// air's colour. Water is no perfect mirror: its ripples, too fine for a pixel, spread each
// reflected ray over a little of the sky, so the mirrored land is paler and its skyline
// softer than the land itself (mirrored as it was, a dark far ridge lay in the lake as a
// hard black silhouette). One more layer where a reflected ray meets the land: no more rays.
#declare WetSandMirrored = texture { WetSand }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
#declare SandMirrored = texture { Sand }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
#declare GrassMirrored = texture { GrassFar }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
#declare ScreeMirrored = texture { Scree }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
#declare RockMirrored = texture { Rock }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
#declare SnowMirrored = texture { Snow }
  texture { pigment { rgbt <0.606453, 0.560564, 0.620586, 0.6> } finish { ambient 0 diffuse 0 emission 1 } }
// grass on gentle slopes, scree at the foot of the rock, rock on steep slopes (by
// GroundSteepness: degrees, with a noise, in the ground's map units)
#declare VegetationMirrored = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [23/90 GrassMirrored]
    [34/90 ScreeMirrored]
    [43/90 RockMirrored]
  }
}
// above the snow line snow lies where the slope holds it, rock shows on the cliffs
#declare SnowCoverMirrored = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [38/90 SnowMirrored]
    [50/90 RockMirrored]
  }
}
// by altitude (0..1 over the ground's span): wet sand at the water, sand along the
// shore, then vegetation, then bare rock, then snow
#declare GroundMirrored = texture {
  function { GroundBand(y - floor(y), GroundJitter(x, y, z)) }
  texture_map {
    [0 WetSandMirrored]
    [0.2 SandMirrored]
    [0.4 VegetationMirrored]
    [0.6 RockMirrored]
    [0.8 SnowCoverMirrored]
  }
  scale 12079
  translate y*-1277
}
// Where the terrain rises above the cloud base: the slices in front of it, layered
// over each ground texture (a texture map cannot be layered over), the ground's
// scale and translation undone for them.
#declare WetSandUnderClouds = texture { WetSand }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
#declare SandUnderClouds = texture { Sand }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
#declare GrassUnderClouds = texture { GrassFar }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
#declare ScreeUnderClouds = texture { Scree }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
#declare RockUnderClouds = texture { Rock }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
#declare SnowUnderClouds = texture { Snow }
  texture { CloudSeen3 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen2 translate -y*-1277 scale 1/12079 }
  texture { CloudSeen1 translate -y*-1277 scale 1/12079 }
// grass on gentle slopes, scree at the foot of the rock, rock on steep slopes (by
// GroundSteepness: degrees, with a noise, in the ground's map units)
#declare VegetationUnderClouds = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [23/90 GrassUnderClouds]
    [34/90 ScreeUnderClouds]
    [43/90 RockUnderClouds]
  }
}
// above the snow line snow lies where the slope holds it, rock shows on the cliffs
#declare SnowCoverUnderClouds = texture {
  function { GroundSteepness(x*12079, z*12079) }
  texture_map {
    [38/90 SnowUnderClouds]
    [50/90 RockUnderClouds]
  }
}
// by altitude (0..1 over the ground's span): wet sand at the water, sand along the
// shore, then vegetation, then bare rock, then snow
#declare GroundUnderClouds = texture {
  function { GroundBand(y - floor(y), GroundJitter(x, y, z)) }
  texture_map {
    [0 WetSandUnderClouds]
    [0.2 SandUnderClouds]
    [0.4 VegetationUnderClouds]
    [0.6 RockUnderClouds]
    [0.8 SnowCoverUnderClouds]
  }
  scale 12079
  translate y*-1277
}

// The terrain's stand-in for the sun's shadows: the same height
// function sampled on a grid (a height field traces several times faster than
// the isosurface), lowered a little so that it never rises through the terrain
// it stands for and shades it by mistake. The grid follows the picture (it is
// built at every parse: 520 x 346 at most, cells of
// about a pixel across the view (coarser showed steps in shadows at 160 x 120), so a small picture parses fast.
// It is one height field per terrain slice, cut at the grid row nearest the slice's
// edge (neighbours share that row), so that each slice knows the highest ground in
// its part: the slice's box stops just above it (TerrainTop), and a ray that passes
// above the mountains leaves the box sooner and is searched over less of its way.
#declare StandInColumns = min(520, max(120, int(image_width*3)));
#declare StandInRows = min(346, max(30, int(StandInColumns*346/520)));
#declare StandInRowStep = 140000/(StandInRows - 1);
#declare StandInColumnStep = 220000/(StandInColumns - 1);
#macro StandInRow(Z) min(StandInRows - 1, int((Z)/StandInRowStep + 0.5)) #end
// The water's mirror (below) is half of a grid of its own, as fine as the stand-in's was.
#declare MirrorColumns = min(600, max(120, int(image_width*3)));
#declare MirrorRows = min(400, max(30, int(MirrorColumns*400/600)));
// How far the stand-in lies under the terrain at a distance: the lowland's drop short of
// the mountains, growing with their weight (the terrain's ramp) to the whole relief's.
#declare StandInDrop = function(Z) {
  48.2 + (275 - 48.2)
  * pow(min(1, max(0, (Z - 2988)/17928)), 2)*(3 - 2*min(1, max(0, (Z - 2988)/17928)))
}
// No shadow ray from the ground in view (|x| <= 0.75 z + 500 m) reaches the ground
// beyond the view's west edge (the sun's side: scene.stand_in_crop), so the grid is
// sampled up to two cells beyond it (a cell's triangles reach one) and lies at its bottom past it.
#declare StandInKeep = 500 + 2*(StandInColumnStep + StandInRowStep);
// the grid's rows First to Last (0 nearest the camera)
#macro StandInPart(First, Last)
  height_field {
    function StandInColumns, Last - First + 1 {
      select((-110000 + x*220000) + 0.75*StandInRowStep*(Last - y*(Last - First)) + StandInKeep, 0,
      (Height(-110000 + x*220000, StandInRowStep*(Last - y*(Last - First)))
       - StandInDrop(StandInRowStep*(Last - y*(Last - First))) - -1276)
      / 12077)
    }
    no_image
    scale <220000, 12077, StandInRowStep*(Last - First)>
    translate <-110000, -1276, StandInRowStep*First>
    // Seen by no camera ray and no reflection (the water mirrors WaterMirror), only by the
    // sun's shadow rays: plain and opaque. A shadow ray evaluates the texture where it meets
    // the stand-in (is it transparent?), and the ground's texture cost two functions, four
    // heights for its steepness among them, for every shaded point of a low sun (a quarter of
    // some drafts' CPU-seconds, the same pictures); not smooth either (its normals are never used).
    pigment { rgb 0 }
    scale 0.001
  }
#end
// How far a point of a slice's box (which reaches 100 m into its neighbours)
// can lie from the nearest sample of its part: the ground rises at most this times
// its steepest slope above the highest sample.
#declare StandInReach = sqrt(pow(StandInColumnStep/2, 2) + pow(StandInRowStep/2 + 100, 2));
#declare StandIn1 = StandInPart(0, StandInRow(5000))
#declare TerrainTop1 = min(992.313, max_extent(StandIn1).y*1000 + 275 + 0.58783*StandInReach + 1);
#declare StandIn2 = StandInPart(StandInRow(5000), StandInRow(10000))
#declare TerrainTop2 = min(4142.97, max_extent(StandIn2).y*1000 + 275 + 1.8976*StandInReach + 1);
#declare StandIn3 = StandInPart(StandInRow(10000), StandInRow(17500))
#declare TerrainTop3 = min(9883.23, max_extent(StandIn3).y*1000 + 275 + 3.16072*StandInReach + 1);
#declare StandIn4 = StandInPart(StandInRow(17500), StandInRow(30100))
#declare TerrainTop4 = min(10801, max_extent(StandIn4).y*1000 + 275 + 3.16521*StandInReach + 1);
#declare StandIn5 = StandInPart(StandInRow(30100), StandInRow(45000))
#declare TerrainTop5 = min(10801, max_extent(StandIn5).y*1000 + 275 + 3.19256*StandInReach + 1);
#declare StandIn6 = StandInPart(StandInRow(45000), StandInRow(70000))
#declare TerrainTop6 = min(10801, max_extent(StandIn6).y*1000 + 275 + 3.19256*StandInReach + 1);
#declare StandIn7 = StandInPart(StandInRow(70000), StandInRows - 1)
#declare TerrainTop7 = min(10801, max_extent(StandIn7).y*1000 + 275 + 3.19256*StandInReach + 1);
// Finer stand-ins nested in the grid by distance, casting the sun's shadows only: the grid's
// cells span hundreds of metres, so near ridges and bumps cast polygons with straight edges,
// and the drop that covers its error between samples hides the mountains' gullies. Each band
// samples the view to its far edge (and beyond it on the sun's side) with cells of its own
// (coarser in a small picture, as the grid's), lowered by 5 m and the grid's drop
// times (its cell over the grid's) squared (the height field's error between its samples
// shrinks so), so it lies above the grid there and casts the shadows; the grid still bounds
// the slices, and casts those of the ground beyond the bands.
#declare StandInFineness = StandInColumns/520;
#declare StandInBand1Columns = max(2, int(10800*StandInFineness/50) + 1);
#declare StandInBand1Rows = max(2, int(6000*StandInFineness/50) + 1);
#declare StandInBand1Share = min(1, 0.0139133/(StandInFineness*StandInFineness));
#declare StandInBand1 = height_field {
  function StandInBand1Columns, StandInBand1Rows {
    select((-5100 + x*10800) + 0.75*(0 + 6000*(1 - y)) + 600, 0,
    (Height(-5100 + x*10800, 0 + 6000*(1 - y))
     - 5 - StandInBand1Share*(StandInDrop(0 + 6000*(1 - y)) - 5) - -1276)
    / 12077)
  }
  no_image
  scale <10800, 12077, 6000>
  translate <-5100, -1276, 0>
  pigment { rgb 0 }
  scale 0.001
}
#declare StandInBand2Columns = max(2, int(40000*StandInFineness/150) + 1);
#declare StandInBand2Rows = max(2, int(18000*StandInFineness/150) + 1);
#declare StandInBand2Share = min(1, 0.125219/(StandInFineness*StandInFineness));
#declare StandInBand2 = height_field {
  function StandInBand2Columns, StandInBand2Rows {
    select((-18800 + x*40000) + 0.75*(6000 + 18000*(1 - y)) + 800, 0,
    (Height(-18800 + x*40000, 6000 + 18000*(1 - y))
     - 5 - StandInBand2Share*(StandInDrop(6000 + 18000*(1 - y)) - 5) - -1276)
    / 12077)
  }
  no_image
  scale <40000, 12077, 18000>
  translate <-18800, -1276, 6000>
  pigment { rgb 0 }
  scale 0.001
}

// The terrain the camera sees, in slices from near to far: one function, but
// each slice has its own tight box and max_gradient (the mountains, and so the
// steepness, grow with distance), so rays through the gentle foreground march
// quickly; and a ray that has met the ground is not tested against the slices
// behind it (POV-Ray's bounding boxes skip them: see World scale above).
// Each slice is written mirrored north-south (z -> -z: its function, box and texture)
// and mirrored back: POV-Ray's isosurface normal is a forward difference (the function
// one accuracy step further along +x, +y and +z), so at a crest the ray just grazes, the
// step went over the crest to its far side, and the crest lines (skylines and every ridge
// in front of farther ground) were dotted with single pixels shaded like the slopes facing
// away; mirrored, the step goes towards the camera (a third to two thirds fewer dots,
// measured; 0.7 % more instructions).
// The height in kilometres at the mirrored point (x, -z), its constants folded for that
// frame: each slice evaluates only the part of it its ground needs (the lowland alone short
// of the mountains, no ramp beyond it: scene.slice_kind).
#declare TerrainMountains = function(r, n) {
  r*(0.166121177568 + 0.0485339649944*r)*(2.5 + 8.92857142857*min(0.84, n))
}
// on the ramp, times its smoothstep s^2 (3 - 2s)
#declare TerrainRampMountains = function(r, n, s) {
  r*(0.166121177568 + 0.0485339649944*r)*(2.5 + 8.92857142857*min(0.84, n))*s*s*(3 - 2*s)
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + select(z*-1000 - 2988, 0, TerrainRampMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95), min(1, z*-0.0557786702365 - 0.166666666667)))) }
  contained_by { box { <-110, -0.262784, -5.1>, <110, TerrainTop1*0.001, 0> } }
  max_gradient CameraSteepness + 0.379365
  accuracy 0.003
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop1 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainRampMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95), min(1, z*-0.0557786702365 - 0.166666666667))) }
  contained_by { box { <-110, -0.262784, -10.1>, <110, TerrainTop2*0.001, -4.9> } }
  max_gradient CameraSteepness + 0.988799
  accuracy max(0.003, 2.45*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop2 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainRampMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95), min(1, z*-0.0557786702365 - 0.166666666667))) }
  contained_by { box { <-110, -0.262784, -17.6>, <110, TerrainTop3*0.001, -9.9> } }
  max_gradient CameraSteepness + 1.99879
  accuracy max(0.003, 4.95*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop3 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainRampMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95), min(1, z*-0.0557786702365 - 0.166666666667))) }
  contained_by { box { <-110, -0.262784, -30.2>, <110, TerrainTop4*0.001, -17.4> } }
  max_gradient CameraSteepness + 2.16834
  accuracy max(0.003, 8.7*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop4 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95))) }
  contained_by { box { <-110, -0.262784, -45.1>, <110, TerrainTop5*0.001, -30> } }
  max_gradient CameraSteepness + 3.19256
  accuracy max(0.003, 15*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop5 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95))) }
  contained_by { box { <-110, -0.262784, -70.1>, <110, TerrainTop6*0.001, -44.9> } }
  max_gradient CameraSteepness + 3.19256
  accuracy max(0.003, 22.45*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop6 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
isosurface {
  // in kilometres, like its box and accuracy: the height function works in
  // metres, and max_gradient has no unit (metres per metre)
  function { y - (-1 + 1.6*f_noise3d(x*0.0833333 + 3.82744846902, 0, z*-0.0833333 + 2.8333322)
      + TerrainMountains(f_ridged_mf(x*0.0416667 + 1.91372653098 + 0.0416667*sin(z*-0.261799 + 10.201166), 0, z*-0.0416667 + 1.4166678 + 0.0416667*sin(x*0.261799 + 12.4242709906),
                    0.9, 2.1, 5, 1.25, 0.934902, 2), f_noise3d(x*0.025 + 18.448235, 0, z*-0.025 + 4.95))) }
  contained_by { box { <-110, -0.262784, -140>, <110, TerrainTop7*0.001, -69.9> } }
  max_gradient CameraSteepness + 3.19256
  accuracy max(0.003, 34.95*PixelAngle)
  // no faces of its own: where a ray meets the ground right at a slice's
  // edge, it shades as ground, never as the side of a box
  open
  #if (TerrainTop7 > 10246.3)
  texture { GroundUnderClouds scale 0.001 scale <1, 1, -1> }
  #else
  texture { Ground scale 0.001 scale <1, 1, -1> }
  #end
  no_shadow
  no_reflection
  scale <1, 1, -1>
}
// The terrain's shadows: the stand-in casts them (the isosurface is no_shadow: a shadow
// ray for every lit point searching it would cost a third more). Lowered under the terrain,
// it never shades a slope facing the sun, and a ridge shades the valley behind it. It is lit
// by lights of its own, the same but casting no shadow, so a reflected slope is lit as if
// nothing stood between it and the sun. (Until this version a shadow-only copy of the
// terrain's coarse octaves, 25 m lower, was searched along the sun as well: it lay under the
// stand-in where ridges cast their shadows, so it shaded nothing the stand-in did not, and
// cost up to half a low-sun picture's CPU.)
// What the water mirrors: the same height function on a grid half as fine each way, not
// lowered (the shadows' stand-in lies 275 m under the ground: mirrored, the
// shore and the land just behind it sank under the water, and the lake showed the far hills
// as a dark band at its edge); neither seen by the camera nor casting shadows.
#declare WaterMirror = height_field {
  function int(MirrorColumns/2), int(MirrorRows/2) {
    (Height(-110000 + x*220000, 140000*(1 - y)) - -1276)/12077
  }
  smooth
  scale <220000, 12077, 140000>
  translate <-110000, -1276, 0>
  texture { GroundMirrored }
  scale 0.001
  no_image
  no_shadow
}
light_group {
  object { StandIn1 no_reflection }
  object { StandIn2 no_reflection }
  object { StandIn3 no_reflection }
  object { StandIn4 no_reflection }
  object { StandIn5 no_reflection }
  object { StandIn6 no_reflection }
  object { StandIn7 no_reflection }
  object { StandInBand1 no_reflection }
  object { StandInBand2 no_reflection }
  object { WaterMirror }
  Sun(false)
  SkyLights()
  global_lights off
}

// ---- water (water_level, water_waves, water_roughness) -------------------
// Calm water: a few small octaves of bumps (the swell, two finer wave trains, the
// ripples), each tilting the surface by at most 0.1 (about 6 degrees), so that no
// reflected ray points into the water and the stand-in's shores are not mirrored as
// blots. Each octave fades out with distance from the camera where a pixel no longer
// resolves it (1 - distance/R of a spherical pattern; full strength up to 0.6 R, where
// the map's last entry stands alone), so the far water is smooth, not glittering.
// Within that, its tilt stays under a share of the angle the camera's rays meet the
// water at: WaveReach(S) is the distance where a strength S reaches it, and beyond it
// the strength falls as 1/distance (the inner map: S/2 at twice the distance, ...,
// S/16 from 16 times on; the slopes a real swell would hide behind its crests from a
// grazing view). Reflection follows Fresnel: weak looking down, mirror-like at grazing
// angles. The water's colour is its depth's (the water level less the terrain's
// height): the sand's colour, darkened and tinted, at the shore, the deep water's
// beyond a few tens of metres.
#macro WaveReach(S) (0.5*max(1, 1800 - -260.784)/max(S, 0.001)) #end
// The shore is soft: over the first 2.98 m of depth the water mirrors less
// (a film over the wet sand), so the waterline is no hard rim of reflected sky; beyond
// it the water's own texture stands alone (the map computes both only in between).
plane {
  y, -260.784
  texture {
    function { min(1, max(0, (-260.784 - Height(x, z))/2.98)) }
    texture_map {
      [0 pigment {
      function { min(1, max(0, (-260.784 - Height(x, z))/30)) }
      color_map {
        [0 rgb <0.201875, 0.177392, 0.077626>]
        [0.15 rgb <0.0569061, 0.0894264, 0.0516605>]
        [1 rgb <0.006, 0.024, 0.036>]
      }
    }
    normal {
      average
      normal_map {
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0446/16 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.5 bumps 0.0446/8 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.75 bumps 0.0446/4 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.875 bumps 0.0446/2 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.9375 bumps 0.0446/1 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                  }
                  scale 16*WaveReach(0.0446)/1.6*Resolved(74.4)]
           }
           scale 1.6*Resolved(74.4)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.03791/16 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.5 bumps 0.03791/8 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.75 bumps 0.03791/4 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.875 bumps 0.03791/2 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.9375 bumps 0.03791/1 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                  }
                  scale 16*WaveReach(0.03791)/1.6*Resolved(32.3478)]
           }
           scale 1.6*Resolved(32.3478)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.03122/16 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.5 bumps 0.03122/8 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.75 bumps 0.03122/4 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.875 bumps 0.03122/2 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.9375 bumps 0.03122/1 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                  }
                  scale 16*WaveReach(0.03122)/1.6*Resolved(14.5882)]
           }
           scale 1.6*Resolved(14.5882)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0879529/16 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.5 bumps 0.0879529/8 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.75 bumps 0.0879529/4 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.875 bumps 0.0879529/2 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.9375 bumps 0.0879529/1 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                  }
                  scale 16*WaveReach(0.0879529)/1.6*Resolved(22.5)]
           }
           scale 1.6*Resolved(22.5)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0657059/16 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.5 bumps 0.0657059/8 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.75 bumps 0.0657059/4 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.875 bumps 0.0657059/2 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.9375 bumps 0.0657059/1 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                  }
                  scale 16*WaveReach(0.0657059)/1.6*Resolved(8.33333)]
           }
           scale 1.6*Resolved(8.33333)]
      }
    }
    finish {
      ambient 0 diffuse 0.6
      specular 0.152047 roughness 0.00423529
      reflection { 0.0496471*0.75, 0.644941*0.75 fresnel on }
      conserve_energy
    }]
      [1 pigment {
      function { min(1, max(0, (-260.784 - Height(x, z))/30)) }
      color_map {
        [0 rgb <0.201875, 0.177392, 0.077626>]
        [0.15 rgb <0.0569061, 0.0894264, 0.0516605>]
        [1 rgb <0.006, 0.024, 0.036>]
      }
    }
    normal {
      average
      normal_map {
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0446/16 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.5 bumps 0.0446/8 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.75 bumps 0.0446/4 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.875 bumps 0.0446/2 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                    [0.9375 bumps 0.0446/1 scale <148.8, 148.8, 74.4>/(16*WaveReach(0.0446))]
                  }
                  scale 16*WaveReach(0.0446)/1.6*Resolved(74.4)]
           }
           scale 1.6*Resolved(74.4)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.03791/16 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.5 bumps 0.03791/8 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.75 bumps 0.03791/4 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.875 bumps 0.03791/2 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                    [0.9375 bumps 0.03791/1 scale <64.6957, 64.6957, 32.3478>/(16*WaveReach(0.03791))]
                  }
                  scale 16*WaveReach(0.03791)/1.6*Resolved(32.3478)]
           }
           scale 1.6*Resolved(32.3478)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.03122/16 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.5 bumps 0.03122/8 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.75 bumps 0.03122/4 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.875 bumps 0.03122/2 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                    [0.9375 bumps 0.03122/1 scale <29.1765, 29.1765, 14.5882>/(16*WaveReach(0.03122))]
                  }
                  scale 16*WaveReach(0.03122)/1.6*Resolved(14.5882)]
           }
           scale 1.6*Resolved(14.5882)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0879529/16 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.5 bumps 0.0879529/8 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.75 bumps 0.0879529/4 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.875 bumps 0.0879529/2 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                    [0.9375 bumps 0.0879529/1 scale <45, 45, 22.5>/(16*WaveReach(0.0879529))]
                  }
                  scale 16*WaveReach(0.0879529)/1.6*Resolved(22.5)]
           }
           scale 1.6*Resolved(22.5)]
        [1 spherical normal_map {
             [0.0 bumps 0]
             [0.4 spherical normal_map {
                    [0.0 bumps 0.0657059/16 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.5 bumps 0.0657059/8 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.75 bumps 0.0657059/4 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.875 bumps 0.0657059/2 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                    [0.9375 bumps 0.0657059/1 scale <16.6667, 16.6667, 8.33333>/(16*WaveReach(0.0657059))]
                  }
                  scale 16*WaveReach(0.0657059)/1.6*Resolved(8.33333)]
           }
           scale 1.6*Resolved(8.33333)]
      }
    }
    finish {
      ambient 0 diffuse 0.6
      specular 0.152047 roughness 0.00423529
      reflection { 0.0496471*1, 0.644941*1 fresnel on }
      conserve_energy
    }]
    }
  }
  interior { ior 1.33 }
  scale 0.001
}

// ---- the clouds' surfaces (see the clouds above) ---------------------------
// for the camera only (no reflection sees it)
sphere {
  <0, 1800, 0>, 1000000000
  texture { CloudSeen3 }
  texture { CloudSeen2 }
  texture { CloudSeen1 }
  hollow
  no_shadow
  no_reflection
  scale 0.001
}
// for the reflections only (no camera ray sees it)
plane {
  y, 10246.3
  texture {
    pigment {
      function { max(0, 1 - sqrt((x*x + z*z)*pow((10290.2 - CloudMirror)/(y - CloudMirror), 2) + 10290.2*10290.2)/(10*10290.2)) }
      pigment_map {
        [0.0 rgbt <0.9, 0.588198, 0.407634, 1>]
        [0.5 function { CloudShade(x*(10290.2 - CloudMirror)/(y - CloudMirror), 10290.2, z*(10290.2 - CloudMirror)/(y - CloudMirror), 709.804) }
             pigment_map {
               [0 function { CloudValue(x*(10290.2 - CloudMirror)/(y - CloudMirror), 10290.2, z*(10290.2 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.9, 0.588198, 0.407634, 1>]
                    [0.335686 rgbt <0.9, 0.588198, 0.407634, 1>]
                    [0.515686 rgbt <0.9, 0.588198, 0.407634, 0.868956>]
                    [1.00 rgbt <0.9, 0.588198, 0.407634, 0.669434>]
                  }]
               [1 function { CloudValue(x*(10290.2 - CloudMirror)/(y - CloudMirror), 10290.2, z*(10290.2 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.9, 0.610271, 0.502201, 1>]
                    [0.335686 rgbt <0.9, 0.610271, 0.502201, 1>]
                    [0.515686 rgbt <0.9, 0.610271, 0.502201, 0.868956>]
                    [1.00 rgbt <0.645366, 0.437609, 0.360115, 0.669434>]
                  }]
             }]
      }
    }
    finish { ambient 0 diffuse 0 emission 1 }
  }
  texture {
    pigment {
      function { max(0, 1 - sqrt((x*x + z*z)*pow((10268.2 - CloudMirror)/(y - CloudMirror), 2) + 10268.2*10268.2)/(10*10268.2)) }
      pigment_map {
        [0.0 rgbt <0.9, 0.588997, 0.411057, 1>]
        [0.5 function { CloudShade(x*(10268.2 - CloudMirror)/(y - CloudMirror), 10268.2, z*(10268.2 - CloudMirror)/(y - CloudMirror), 819.608) }
             pigment_map {
               [0 function { CloudValue(x*(10268.2 - CloudMirror)/(y - CloudMirror), 10268.2, z*(10268.2 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.9, 0.588997, 0.411057, 1>]
                    [0.335686 rgbt <0.9, 0.588997, 0.411057, 1>]
                    [0.515686 rgbt <0.9, 0.588997, 0.411057, 0.868956>]
                    [1.00 rgbt <0.9, 0.588997, 0.411057, 0.669434>]
                  }]
               [1 function { CloudValue(x*(10268.2 - CloudMirror)/(y - CloudMirror), 10268.2, z*(10268.2 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.876448, 0.596325, 0.497735, 1>]
                    [0.335686 rgbt <0.876448, 0.596325, 0.497735, 1>]
                    [0.515686 rgbt <0.876448, 0.596325, 0.497735, 0.868956>]
                    [1.00 rgbt <0.604038, 0.410981, 0.343033, 0.669434>]
                  }]
             }]
      }
    }
    finish { ambient 0 diffuse 0 emission 1 }
  }
  texture {
    pigment {
      function { max(0, 1 - sqrt((x*x + z*z)*pow((10246.3 - CloudMirror)/(y - CloudMirror), 2) + 10246.3*10246.3)/(10*10246.3)) }
      pigment_map {
        [0.0 rgbt <0.9, 0.589827, 0.414614, 1>]
        [0.5 function { CloudShade(x*(10246.3 - CloudMirror)/(y - CloudMirror), 10246.3, z*(10246.3 - CloudMirror)/(y - CloudMirror), 929.412) }
             pigment_map {
               [0 function { CloudValue(x*(10246.3 - CloudMirror)/(y - CloudMirror), 10246.3, z*(10246.3 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.9, 0.589827, 0.414614, 1>]
                    [0.335686 rgbt <0.9, 0.589827, 0.414614, 1>]
                    [0.515686 rgbt <0.9, 0.589827, 0.414614, 0.868956>]
                    [1.00 rgbt <0.9, 0.589827, 0.414614, 0.669434>]
                  }]
               [1 function { CloudValue(x*(10246.3 - CloudMirror)/(y - CloudMirror), 10246.3, z*(10246.3 - CloudMirror)/(y - CloudMirror)) }
                  color_map {
                    [0.00 rgbt <0.82434, 0.562752, 0.476197, 1>]
                    [0.335686 rgbt <0.82434, 0.562752, 0.476197, 1>]
                    [0.515686 rgbt <0.82434, 0.562752, 0.476197, 0.868956>]
                    [1.00 rgbt <0.568126, 0.387842, 0.328189, 0.669434>]
                  }]
             }]
      }
    }
    finish { ambient 0 diffuse 0 emission 1 }
  }
  hollow
  no_shadow  // cloud shadows cost a third of the picture's time (measured): none
  no_image
  scale 0.001
}
