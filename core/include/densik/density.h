// Workspace density functions (paper section 2): the function itself (density_function.h) and
// the densities of a manipulator's sections with their build (section_densities.h).
#pragma once

#include "densik/density_function.h"   // IWYU pragma: export
#include "densik/section_densities.h"  // IWYU pragma: export
