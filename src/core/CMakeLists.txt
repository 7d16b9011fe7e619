poise_layer(core DEPS Eigen3::Eigen LAPACK::LAPACK)
# Eigen's alignment is part of the ABI of every poise type that holds a fixed-size Eigen
# member: code built against poise must use the same instruction set as poise itself.
if(POISE_NATIVE)
  target_compile_options(poise_core INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()
# The Eigen instantiations' own unit: its macro must come before every include of the header.
set_source_files_properties(eigen_instances.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
