/* The hybrid controller's additions to the firmware's SWIG interface (bindings/cffirmware.i).
 * scripts/crazyflie.sh appends this file to a copy of that interface, so that the host
 * module cffirmware also wraps controllerOutOfTree{Init,Test,} and the
 * controllerOutOfTreeHybrid* settings and getters of src/controller_hybrid.h (the firmware
 * checkout is not edited). controller_hybrid.h is found through -I examples/c/crazyflie/src,
 * given to swig and to setup.py's build_ext. */

%{
#include "controller_hybrid.h"
%}

%include "controller_hybrid.h"
