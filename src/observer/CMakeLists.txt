poise_layer(observer DEPS poise_core poise_linalg poise_ident TEST_DEPS poise_stage)
