/* SPDX-License-Identifier: BSD-3-Clause */
/* uart.h: the USART1 host link with ring buffers: RX bytes go into the RX
 * ring in the USART interrupt, TX bytes leave from the TX ring in the same
 * interrupt (TXE). Neither side blocks: a full ring drops the new bytes and
 * counts them (uart_stats). Single producer, single consumer per ring. */
#ifndef MW_FW_UART_H
#define MW_FW_UART_H

#include <stddef.h>
#include <stdint.h>

#define UART_RX_SIZE 1024u   /* power of two */
#define UART_TX_SIZE 4096u   /* power of two: a few periods of telemetry */

typedef struct uart_stats {
    uint32_t rx_bytes, rx_dropped, rx_overrun, tx_bytes, tx_dropped;
} uart_stats;

void   uart_init(uint32_t pclk_hz, uint32_t baud);
int    uart_getc(void);                          /* -1 when empty */
/* all of len or nothing (0 bytes queued and len counted as dropped) */
int    uart_write(const uint8_t *buf, size_t len);
size_t uart_tx_free(void);
void   uart_pump(void);                          /* main loop: send while TXE */
void   uart_get_stats(uart_stats *s);

#endif
