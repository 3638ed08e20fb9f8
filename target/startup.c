/*
 * Bare-metal start of the target harness (Cortex-M4F / M7 under QEMU's
 * mps2-an386 / mps2-an500): the vector table, the reset handler (FPU on,
 * .bss cleared, newlib's semihosting set up) and the fault handlers, which
 * report through semihosting and stop QEMU.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

extern uint32_t __bss_start__;
extern uint32_t __bss_end__;
extern uint32_t __stack_top;
extern void initialise_monitor_handles(void);
extern void __libc_init_array(void);
extern int main(void);

void reset_handler(void);
void fault_handler(void);

#define CPACR (*(volatile uint32_t *)0xE000ED88UL)

__attribute__((section(".vectors"), used))
static const uintptr_t vectors[16] = {
    (uintptr_t)&__stack_top,
    (uintptr_t)reset_handler,
    (uintptr_t)fault_handler, /* NMI */
    (uintptr_t)fault_handler, /* HardFault */
    (uintptr_t)fault_handler, /* MemManage */
    (uintptr_t)fault_handler, /* BusFault */
    (uintptr_t)fault_handler, /* UsageFault */
    0U, 0U, 0U, 0U,
    (uintptr_t)fault_handler, /* SVC */
    (uintptr_t)fault_handler, /* DebugMon */
    0U,
    (uintptr_t)fault_handler, /* PendSV */
    (uintptr_t)fault_handler, /* SysTick */
};

void fault_handler(void)
{
    puts("FAULT");
    exit(3);
}

void reset_handler(void)
{
    uint32_t *p;
    CPACR |= (0xFU << 20); /* CP10, CP11: full access to the FPU */
    __asm volatile ("dsb\n\tisb" ::: "memory");
    for (p = &__bss_start__; p < &__bss_end__; ++p) {
        *p = 0U;
    }
    initialise_monitor_handles();
    __libc_init_array();
    exit(main());
}

/* newlib's __libc_init_array and __libc_fini_array call these: nothing to do */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}
