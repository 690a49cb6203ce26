# Copies the viewer (clients/web/src) and the three.js files it imports (from clients/web/node_modules,
# installed by `npm ci` in clients/web) into the folder the server serves at /ui.
# cmake -DSRC=<clients/web> -DDST=<build>/bin/web -P copy_assets.cmake
file(MAKE_DIRECTORY ${DST}/vendor)
file(GLOB files ${SRC}/src/*)
file(COPY ${files} DESTINATION ${DST})
set(three ${SRC}/node_modules/three)
if(EXISTS ${three}/build/three.module.js)
  file(COPY ${three}/build/three.module.js ${three}/build/three.core.js ${three}/LICENSE
       DESTINATION ${DST}/vendor)
  # The controls import the bare name 'three'; served without an import map they import the file.
  file(READ ${three}/examples/jsm/controls/OrbitControls.js controls)
  string(REPLACE "from 'three'" "from './three.module.js'" controls "${controls}")
  file(WRITE ${DST}/vendor/OrbitControls.js "${controls}")
else()
  message(STATUS "three.js is not installed (npm ci in clients/web): the viewer's 3D view is off")
endif()
