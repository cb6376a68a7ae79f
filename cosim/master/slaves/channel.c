/* The hand-off of the per-call isolation's shared-memory channel (channel.py): a sequence
 * word in memory both processes map, bumped by the side that hands over and waited for by
 * the other — spinning a short while (the other side usually answers within microseconds),
 * then sleeping in the kernel (a Linux futex) in slices, so that the waiting Python side can
 * check its deadline, the other process's life and Ctrl-C between slices. */
#define _GNU_SOURCE
#include <linux/futex.h>
#include <stdint.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* *word += 1, then wake its waiter */
void ch_ring(volatile int32_t *word) {
    __atomic_add_fetch(word, 1, __ATOMIC_SEQ_CST);
    syscall(SYS_futex, (int32_t *)word, FUTEX_WAKE, 1, NULL, NULL, 0);
}

/* until *word != seen: spin spin_s seconds, then sleep up to slice_s; 0 changed, 1 not yet */
int ch_wait(volatile int32_t *word, int32_t seen, double spin_s, double slice_s) {
    double until = now_s() + spin_s;
    do {
        if (__atomic_load_n(word, __ATOMIC_SEQ_CST) != seen) return 0;
    } while (now_s() < until);
    struct timespec ts = {(time_t)slice_s, (long)((slice_s - (double)(time_t)slice_s) * 1e9)};
    syscall(SYS_futex, (int32_t *)word, FUTEX_WAIT, seen, &ts, NULL, 0);
    return __atomic_load_n(word, __ATOMIC_SEQ_CST) != seen ? 0 : 1;
}
