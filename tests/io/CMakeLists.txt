aimppi_test(test_io_npz_reader SOURCES test_npz_reader.cpp LIBS aimppi_sim)
