poise_layer(observer DEPS poise_core poise_linalg TEST_DEPS poise_stage)
# The step kernels (internal/step_kernel.h): the portable reference set always, the custom SIMD
# set unless POISE_NO_CUSTOM_KERNELS.
target_sources(poise_observer PRIVATE internal/reference_kernels.cc)
if(POISE_NO_CUSTOM_KERNELS)
  target_compile_definitions(poise_observer PRIVATE POISE_NO_CUSTOM_KERNELS)
else()
  target_sources(poise_observer PRIVATE internal/custom_kernels.cc)
endif()
# The kernels stay translation units of their own in a unity build: their code and inlining do
# not depend on what else a batch holds.
set_source_files_properties(internal/reference_kernels.cc internal/custom_kernels.cc
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
if(TARGET poise_observer_tests)
  target_include_directories(poise_observer_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()
