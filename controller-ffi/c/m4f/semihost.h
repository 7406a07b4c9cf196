/* ARM semihosting (QEMU -semihosting-config enable=on): console and exit. */
#ifndef DSR_SEMIHOST_H
#define DSR_SEMIHOST_H
int semihost_call(int op, const void *arg);
void semihost_write0(const char *s);
void semihost_exit(int code);
#endif
