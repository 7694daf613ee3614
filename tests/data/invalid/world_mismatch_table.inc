world warehouse
condition charged = battery > 50
