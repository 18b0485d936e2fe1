// Included by pov_passthrough.proc (render pov include): POV-Ray SDL for what procc does not
// model.  An isosurface: a sphere pushed in and out by noise.
#include "functions.inc"
#declare Lumpy = isosurface {
  function { sqrt(x*x + y*y + z*z) - 0.8 + f_noise3d(x*3, y*3, z*3) * 0.35 }
  contained_by { sphere { 0, 1.3 } }
  max_gradient 2.5
  accuracy 0.001
}
