/* The recorded mission inputs (firmware/data/mission.bin), linked read-only. */
    .section .rodata.mission, "a"
    .balign 4
    .global mission_table
    .global mission_table_end
mission_table:
    .incbin MISSION_BIN
mission_table_end:
    .section .note.GNU-stack, "", %progbits
