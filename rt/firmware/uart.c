/* SPDX-License-Identifier: BSD-3-Clause */
/* uart.c: USART1 with an RX and a TX ring (uart.h). 8N1, oversampling 16.
 * RX: every byte is taken in the interrupt (RXNE) into the RX ring; the main
 * loop reads it. TX: uart_write queues bytes (interrupts masked for the copy,
 * so the period interrupt and the main loop may both write) and enables the
 * TXE interrupt, which sends from the ring until it is empty; uart_pump, from
 * the main loop, sends too whenever TXE is set (qemu's USART raises its
 * interrupt for RXNE only, so there the pump alone drains the ring). */
#include "regs.h"
#include "board.h"
#include "uart.h"

static volatile uint8_t rx_buf[UART_RX_SIZE], tx_buf[UART_TX_SIZE];
static volatile uint32_t rx_head, rx_tail, tx_head, tx_tail;
static volatile uart_stats st;

void uart_init(uint32_t pclk_hz, uint32_t baud)
{
    USART_CR1(USART1_BASE) = 0u;
    USART_BRR(USART1_BASE) = (pclk_hz + baud / 2u) / baud;
    USART_CR1(USART1_BASE) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
}

void fw_usart1_isr(void)
{
    uint32_t sr = USART_SR(USART1_BASE);
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint8_t c = (uint8_t)USART_DR(USART1_BASE);   /* reading DR clears RXNE and ORE */
        if (sr & USART_SR_ORE)
            st.rx_overrun++;
        if (rx_head - rx_tail < UART_RX_SIZE) {
            rx_buf[rx_head % UART_RX_SIZE] = c;
            rx_head++;
            st.rx_bytes++;
        } else {
            st.rx_dropped++;
        }
    }
    if ((sr & USART_SR_TXE) && (USART_CR1(USART1_BASE) & USART_CR1_TXEIE)) {
        if (tx_tail != tx_head) {
            USART_DR(USART1_BASE) = tx_buf[tx_tail % UART_TX_SIZE];
            tx_tail++;
            st.tx_bytes++;
        }
        if (tx_tail == tx_head)
            USART_CR1(USART1_BASE) &= ~USART_CR1_TXEIE;
    }
}

void uart_pump(void)
{
    uint32_t m = board_irq_save();
    while (tx_tail != tx_head && (USART_SR(USART1_BASE) & USART_SR_TXE)) {
        USART_DR(USART1_BASE) = tx_buf[tx_tail % UART_TX_SIZE];
        tx_tail++;
        st.tx_bytes++;
    }
    board_irq_restore(m);
}

int uart_getc(void)
{
    int c;
    if (rx_tail == rx_head)
        return -1;
    c = rx_buf[rx_tail % UART_RX_SIZE];
    rx_tail++;
    return c;
}

size_t uart_tx_free(void)
{
    return UART_TX_SIZE - (size_t)(tx_head - tx_tail);
}

int uart_write(const uint8_t *buf, size_t len)
{
    uint32_t m = board_irq_save();
    size_t i;
    if (UART_TX_SIZE - (tx_head - tx_tail) < len) {
        st.tx_dropped += (uint32_t)len;
        board_irq_restore(m);
        return 0;
    }
    for (i = 0; i < len; i++)
        tx_buf[(tx_head + i) % UART_TX_SIZE] = buf[i];
    tx_head += (uint32_t)len;
    USART_CR1(USART1_BASE) |= USART_CR1_TXEIE;
    board_irq_restore(m);
    return 1;
}

void uart_get_stats(uart_stats *s)
{
    uint32_t m = board_irq_save();
    s->rx_bytes = st.rx_bytes;
    s->rx_dropped = st.rx_dropped;
    s->rx_overrun = st.rx_overrun;
    s->tx_bytes = st.tx_bytes;
    s->tx_dropped = st.tx_dropped;
    board_irq_restore(m);
}
