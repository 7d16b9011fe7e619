poise_layer(core DEPS Eigen3::Eigen LAPACK::LAPACK)
