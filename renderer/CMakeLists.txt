# eigenpack_renderer: volumes, volume files, transfer functions, the ray caster. No project
# document and no bake types (those are the pipeline's, studio/pipeline).
file(GLOB EIGENPACK_RENDERER_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_renderer ${EIGENPACK_RENDERER_SOURCES})
target_include_directories(eigenpack_renderer PUBLIC include)
target_link_libraries(eigenpack_renderer PUBLIC eigenpack_core PRIVATE ZLIB::ZLIB)
eigenpack_warnings(eigenpack_renderer)
