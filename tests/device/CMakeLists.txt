# Tests of device/ (codecs, transports, tools). Labels: unit, golden, integration.
exotune_add_test(NAME exotune_test_device_codec
  SOURCES ak80_codec_test.cpp can_text_test.cpp mip_codec_test.cpp
  LIBS exotune::device_codec
  LABELS "unit;golden")
