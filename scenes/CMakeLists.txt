# tamar::scenes — procedural estuary and the off-screen renderer (VTK on OSMesa).
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel FiltersSources FiltersGeneral RenderingCore RenderingOpenGL2 ImagingCore)
find_library(OSMESA_LIBRARY NAMES OSMesa REQUIRED)

# The GL shim: see gl_shim/gl_shim.cpp for why it exists and why it is SHARED.
add_library(tamar_gl_shim SHARED gl_shim/gl_shim.cpp)
target_link_libraries(tamar_gl_shim PRIVATE ${OSMESA_LIBRARY} ${CMAKE_DL_LIBS})
tamar_project_options(tamar_gl_shim)

tamar_add_library(NAME scenes
  SOURCES
    src/offscreen_context.cpp
    src/scene_options.cpp
    src/estuary_generator.cpp
    src/textures.cpp
    src/renderer.cpp
    src/camera_sensor.cpp
  PUBLIC_DEPS tamar::sim opencv_core opencv_imgproc
  PRIVATE_DEPS tamar::config ${VTK_LIBRARIES} ${OSMESA_LIBRARY} opencv_imgcodecs)
vtk_module_autoinit(TARGETS tamar_scenes MODULES ${VTK_LIBRARIES})
