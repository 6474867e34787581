deep_offset = 42;
