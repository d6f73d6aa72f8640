# eigenpack_pipeline: the app-level layer the CLI and the studio share -- the project document and
# its settings schema, and the orchestration (render every view, bake with a budget, evaluate).
file(GLOB EIGENPACK_PIPELINE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(eigenpack_pipeline ${EIGENPACK_PIPELINE_SOURCES})
target_include_directories(eigenpack_pipeline PUBLIC include)
target_link_libraries(eigenpack_pipeline PUBLIC eigenpack_renderer eigenpack_core)
eigenpack_warnings(eigenpack_pipeline)
if(EIGENPACK_WITH_CUDA)
  add_subdirectory(cuda) # the whole bake on the GPU (needs renderer/cuda, added before studio/)
endif()
