poise_layer(observer DEPS poise_core poise_linalg TEST_DEPS poise_stage)
